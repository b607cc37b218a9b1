// Running a whole quantized network out of a caller-owned, constexpr-sized activation arena,
// and the two networks of the flight controller: Perception (camera frame -> 5 waypoints) and
// CfnNet (waypoints + state -> TAER sticks). Q16.16 in and out, integer maths only.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/core/nn/kernels.hpp"
#include "shared/nn/budget.hpp"
#include "shared/nn/network_spec.hpp"

namespace cfn::nn {

// Version of the layout of firmware/weights/<net>_weights.{h,cpp}; the exporter writes it and
// the generated header static_asserts it equals this.
constexpr uint32_t kWeightsFormatVersion = 2;  // 2: per-input CFN quantization (InputQuantization)

// Two ping-pong buffers of BufferBytes each (CMSIS-NN style: the caller owns the memory).
// Layer i < N-1 writes buffer i % 2; the network input may live in `second`, never in `first`.
template <std::size_t BufferBytes>
struct ActivationArena {
  std::array<int8_t, BufferBytes> first;
  std::array<int8_t, BufferBytes> second;
};

// The shape fields of a layer as the exporter wrote them, compared against the spec at compile
// time so that a stale weights header does not build.
struct LayerShape {
  spec::Op op;
  int32_t in_h, in_w, in_c, out_c, kernel, stride, pad;
  bool relu;
};

constexpr bool shape_matches(const LayerShape& s, const spec::Layer& l) {
  return s.op == l.op && s.in_h == l.in_h && s.in_w == l.in_w && s.in_c == l.in_c &&
         s.out_c == l.out_c && s.kernel == l.kernel && s.stride == l.stride && s.pad == l.pad &&
         s.relu == l.relu;
}

template <std::size_t N>
constexpr bool shapes_match(const std::array<LayerShape, N>& shapes,
                            const std::array<spec::Layer, N>& layers) {
  for (std::size_t i = 0; i < N; ++i) {
    if (!shape_matches(shapes[i], layers[i])) return false;
  }
  return true;
}

// How a network's real-valued inputs and outputs map to int8 and Q16.16 (raw int32 = value *
// 65536). Input: q = clamp(requantize(raw_q16, input_multiplier, input_shift) + input_zp),
// i.e. raw * (1 / (65536 * input_scale)). Output: raw_q16 = requantize(q - output_zp,
// output_multiplier, output_shift), i.e. (q - zp) * output_scale * 65536.
struct IoQuantization {
  int32_t input_zero_point;
  int32_t input_multiplier;
  int32_t input_shift;
  int32_t output_zero_point;
  int32_t output_multiplier;
  int32_t output_shift;
};

// One network input's own Q16.16 -> int8 conversion (a network with per-input scales, the
// CFN): q_i = clamp(requantize(raw_q16, multiplier, shift) + zero_point), i.e. raw * (1 / (65536
// * scale_i)). The exporter folds each scale_i into layer 0 (weights and bias), so layer 0 reads
// the int8 vector as one tensor of scale 1 and zero point 0.
struct InputQuantization {
  int32_t zero_point;
  int32_t multiplier;
  int32_t shift;
};

template <std::size_t N>
struct QuantizedModel {
  std::array<QuantizedLayer, N> layers;
  IoQuantization io;  // with per-input scales the io.input_* fields are unused (0)
  // Per-input conversions (input_count of them), or nullptr / 0 when the network has none
  // (the perception network: its input is the camera frame).
  const InputQuantization* inputs;
  int32_t input_count;
  uint64_t model_hash;  // FNV-1a 64 over the arrays, see docs/nn-int8.md
  uint32_t format_version;
};

// Runs the layers in order. Checks every layer first (nothing is computed on a bad network).
template <std::size_t N, std::size_t BufferBytes>
Status run_network(const std::array<spec::Layer, N>& layers, const QuantizedLayer* quantized,
                   const int8_t* input, int8_t* output, ActivationArena<BufferBytes>& arena) {
  static_assert(N > 0, "a network has at least one layer");
  if (quantized == nullptr || input == nullptr || output == nullptr) return Status::NullPointer;
  if (input == arena.first.data()) return Status::ShapeMismatch;
  for (std::size_t i = 0; i < N; ++i) {
    const Status s = check_layer(layers[i], quantized[i]);
    if (s != Status::Ok) return s;
    if (i > 0 && layers[i].in_size() != layers[i - 1].out_size()) return Status::ShapeMismatch;
    if (i > 0 && quantized[i].input_zero_point != quantized[i - 1].output_zero_point) {
      return Status::BadQuantization;
    }
    if (i + 1 < N && static_cast<std::size_t>(layers[i].out_size()) > BufferBytes) {
      return Status::ArenaTooSmall;
    }
  }
  const int8_t* in = input;
  for (std::size_t i = 0; i < N; ++i) {
    int8_t* out = (i + 1 == N) ? output : (i % 2 == 0 ? arena.first.data() : arena.second.data());
    const Status s = run_layer(layers[i], quantized[i], in, out);
    if (s != Status::Ok) return s;
    in = out;
  }
  return Status::Ok;
}

// FNV-1a 64 over bytes; the model hash chains it over the arrays (little-endian int32).
constexpr uint64_t kFnvOffset = 14695981039346656037ULL;
constexpr uint64_t kFnvPrime = 1099511628211ULL;
uint64_t fnv1a64_int8(uint64_t h, const int8_t* data, int32_t count);
uint64_t fnv1a64_int32(uint64_t h, const int32_t* data, int32_t count);

// The hash of a model's constants, recomputed from its arrays (to compare with model_hash).
template <std::size_t N>
uint64_t compute_model_hash(const std::array<spec::Layer, N>& layers, const QuantizedModel<N>& m) {
  uint64_t h = kFnvOffset;
  for (std::size_t i = 0; i < N; ++i) {
    const QuantizedLayer& q = m.layers[i];
    h = fnv1a64_int8(h, q.weights, layers[i].weight_count());
    h = fnv1a64_int32(h, q.bias, layers[i].out_c);
    h = fnv1a64_int32(h, q.multiplier, layers[i].out_c);
    h = fnv1a64_int32(h, q.shift, layers[i].out_c);
    h = fnv1a64_int32(h, &q.input_zero_point, 1);
    h = fnv1a64_int32(h, &q.output_zero_point, 1);
  }
  const int32_t io[6] = {m.io.input_zero_point,  m.io.input_multiplier,  m.io.input_shift,
                         m.io.output_zero_point, m.io.output_multiplier, m.io.output_shift};
  h = fnv1a64_int32(h, io, 6);
  if (m.inputs == nullptr) return h;
  for (int32_t i = 0; i < m.input_count; ++i) {
    const int32_t v[3] = {m.inputs[i].zero_point, m.inputs[i].multiplier, m.inputs[i].shift};
    h = fnv1a64_int32(h, v, 3);
  }
  return h;
}

// Sizes of the two networks' arenas, from the spec.
constexpr std::size_t kPerceptionBufferBytes =
    static_cast<std::size_t>(spec::budget::max_activation(spec::perception::kLayers));
constexpr std::size_t kCfnBufferBytes =
    static_cast<std::size_t>(spec::budget::max_activation(spec::cfn_net::kLayers));
constexpr std::size_t kFrameBytes =
    static_cast<std::size_t>(spec::kFrameWidth * spec::kFrameHeight * spec::kFrameChannels);
static_assert(2 * kPerceptionBufferBytes <= static_cast<std::size_t>(spec::budget::kMaxArenaBytes),
              "perception arena over budget");
static_assert(kFrameBytes <= kPerceptionBufferBytes, "the frame must fit one arena buffer");

using PerceptionModel = QuantizedModel<spec::perception::kLayers.size()>;
using CfnModel = QuantizedModel<spec::cfn_net::kLayers.size()>;

// Camera frame -> waypoints. The frame's uint8 gray p becomes int8 p - 128 (scale 1/255, zero
// point -128: the float network sees p / 255). Owns its arena (about 30 KiB): place the object
// where the caller wants the memory.
class Perception {
 public:
  explicit Perception(const PerceptionModel& model) : model_(model) {}
  // frame: 64 x 48 gray, row-major, top row first. waypoints_q16: 5 x (x, y, z), body frame,
  // metres, Q16.16 raw.
  Status infer(const uint8_t frame[kFrameBytes], int32_t waypoints_q16[spec::kWaypointValues]);
  // The int8 network output of the last infer() (for tests and telemetry).
  const std::array<int8_t, spec::kWaypointValues>& raw_output() const { return output_; }

 private:
  const PerceptionModel& model_;
  ActivationArena<kPerceptionBufferBytes> arena_{};
  std::array<int8_t, spec::kWaypointValues> output_{};
};

// Waypoints (15) + state (5: roll, pitch rad, body velocity x, y, z m/s) -> TAER sticks. Each
// input has its own scale (model.inputs, kInputs of them; infer() answers BadQuantization
// otherwise).
class CfnNet {
 public:
  explicit CfnNet(const CfnModel& model) : model_(model) {}
  Status infer(const int32_t inputs_q16[spec::cfn_net::kInputs],
               int32_t taer_q16[spec::kStickValues]);
  const std::array<int8_t, spec::kStickValues>& raw_output() const { return output_; }

 private:
  const CfnModel& model_;
  ActivationArena<kCfnBufferBytes> arena_{};
  std::array<int8_t, spec::cfn_net::kInputs> input_{};
  std::array<int8_t, spec::kStickValues> output_{};
};

// The int8 <-> Q16.16 conversions used by infer() (exposed for the tests).
int8_t quantize_q16(int32_t raw_q16, const InputQuantization& input);
int32_t dequantize_q16(int8_t q, const IoQuantization& io);

}  // namespace cfn::nn
