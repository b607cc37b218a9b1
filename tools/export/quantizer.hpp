// Post-training quantization of a float network (learn::NetworkWeights) to the int8 scheme of
// firmware/core/nn (TFLite int8: per-channel symmetric weights, asymmetric activations
// calibrated by min/max per tensor, int32 bias, Q31 multiplier + shift per output channel).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "host_sim/learn/network_weights.hpp"
#include "shared/nn/network_spec.hpp"

namespace cfn::exporter {

// real = scale * (q - zero_point)
struct TensorQuantization {
  double scale = 1.0;
  int32_t zero_point = 0;
};

// A real multiplier M as a Q31 mantissa and a power of two: M ~= multiplier * 2^shift / 2^31,
// multiplier in [2^30, 2^31) (0 for M = 0). Throws ModelError when M is negative, not finite,
// or needs a shift beyond [-31, 30] (then M is flushed to 0 if it is below 2^-32).
struct QuantizedMultiplier {
  int32_t multiplier = 0;
  int32_t shift = 0;
};
QuantizedMultiplier quantize_multiplier(double real_multiplier);

// min/max calibration: the range always contains 0; scale = (max - min) / 255; zero point
// = round(-128 - min / scale) clamped to int8. A degenerate range (all zeros) gets scale 1.
TensorQuantization activation_quantization(double min_value, double max_value);

struct QuantizedLayerData {
  spec::Layer shape{};
  std::vector<int8_t> weights;  // same layout as the float weights
  std::vector<int32_t> bias;
  std::vector<int32_t> multiplier;
  std::vector<int32_t> shift;
  std::vector<double> weight_scale;  // per output channel (documentation / comments only)
  TensorQuantization input;
  TensorQuantization output;
};

// How the network input is quantized.
enum class InputKind {
  CameraFrame,  // uint8 gray p; the float net sees p / 255, int8 is p - 128 (scale 1/255, zp -128)
  Calibrated,   // float inputs, min/max per input over the calibration set (the CFN's Q16.16
                // inputs): each input its own scale and zero point, folded into layer 0
};

// One input's quantization (InputKind::Calibrated): q = clamp(round(x / quant.scale) +
// quant.zero_point), from Q16.16 with from_q16 = 1 / (65536 * quant.scale).
struct InputChannel {
  TensorQuantization quant;
  QuantizedMultiplier from_q16;
};

struct QuantizedNetwork {
  std::string name;
  std::vector<QuantizedLayerData> layers;
  // The tensor layer 0 reads. CameraFrame: 1/255, -128. Calibrated: scale 1, zero point 0 (the
  // per-input scales are folded into layer 0: w'[c][j] = w[c][j] * s_j, and the bias absorbs
  // -sum_j w'q[c][j] * zp_j, so layer 0 computes sum_j w[c][j] * s_j * (q_j - zp_j) + b[c]).
  TensorQuantization input;
  std::vector<InputChannel> inputs;  // Calibrated: one per input; CameraFrame: empty
  TensorQuantization output;
  // Q16.16 <-> int8 at the network boundary (see firmware/core/nn/network.hpp IoQuantization).
  QuantizedMultiplier input_from_q16;   // 1 / (65536 * input.scale)
  QuantizedMultiplier output_to_q16;    // output.scale * 65536
  int calibration_count = 0;
};

// Quantizes `net` using its activations on `calibration` (each one network input as the float
// net reads it). Throws ModelError on an inconsistent network or an empty calibration set.
// fixed_inputs (Calibrated only): the first fixed_inputs.size() inputs take these
// quantizations instead of calibrated ones (an int8 tensor joined from another network).
QuantizedNetwork quantize(const learn::NetworkWeights& net, const std::vector<std::vector<float>>& calibration,
                          InputKind input_kind, const std::vector<TensorQuantization>& fixed_inputs = {});

// The End2End baseline (shared/nn/network_spec.hpp end2end): the trunk reads the camera frame
// (CameraFrame input), the head reads [trunk output | state]: the trunk's int8 output is passed
// on as it is (its values keep the trunk's output quantization), the state values get their
// own calibrated scales; all folded into the head's layer 0. net: the trunk's layers then the
// head's (learn's End2EndModel::weights()); calibration rows [frame / 255 | state].
struct QuantizedEnd2End {
  QuantizedNetwork trunk, head;
};
QuantizedEnd2End quantize_end2end(const learn::NetworkWeights& net, std::size_t trunk_layers,
                                  const std::vector<std::vector<float>>& calibration);

// Float input -> int8 the way the firmware does it (CameraFrame: value * 255 - 128, rounded;
// Calibrated: each value with its own InputChannel).
std::vector<int8_t> quantize_input(const QuantizedNetwork& q, const std::vector<float>& input);
// int8 output -> real.
std::vector<double> dequantize_output(const QuantizedNetwork& q, const std::vector<int8_t>& output);

// FNV-1a 64 over the constants in the order documented in docs/nn-int8.md (the same value the
// firmware's compute_model_hash() gives for the exported arrays).
uint64_t model_hash(const QuantizedNetwork& q);

}  // namespace cfn::exporter
