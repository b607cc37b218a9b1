// The run-time weights file: a QuantizedModel<N> (its layers and its IoQuantization) as bytes,
// so a network can be flown without rebuilding (`cfn race --perception-model FILE`, fc_sil
// --perception-model FILE). The ONE place that writes and reads that layout (docs/nn-int8.md,
// "Run-time weights file"); extend write_io / read_io here when IoQuantization grows.
//
// Freestanding (firmware rules): the reader copies out of a caller's byte buffer into a
// ModelStorage sized from the spec at compile time (static storage, no heap), checks the
// shapes against the spec, every quantization field, and the model hash, and only then hands
// out a QuantizedModel whose pointers view that storage.
//
// Layout, little-endian:
//   "CFNQMDL1" (8) | u32 blob version (kBlobVersion) | u32 weights format version
//   (kWeightsFormatVersion) | u32 layer count N | N x 9 i32 shape (op, in_h, in_w, in_c, out_c,
//   kernel, stride, pad, relu) | per layer: i32 input_zero_point, i32 output_zero_point,
//   int8 weights[weight_count], i32 bias[out_c], multiplier[out_c], shift[out_c] |
//   6 x i32 IoQuantization (input zp, multiplier, shift, output zp, multiplier, shift) |
//   u32 input count K (0, or one per network input: the CFN's per-input scales, weights
//   format 2) | K x 3 i32 InputQuantization (zero point, multiplier, shift) |
//   u64 model hash (compute_model_hash, which covers the per-input conversions too).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/core/nn/network.hpp"
#include "shared/nn/network_spec.hpp"

namespace cfn::nn {

constexpr uint32_t kBlobVersion = 2;  // 2: per-input conversions after the IoQuantization
constexpr uint8_t kBlobMagic[8] = {'C', 'F', 'N', 'Q', 'M', 'D', 'L', '1'};

enum class BlobStatus : uint8_t {
  Ok,
  Truncated,        // the bytes end before the layout does
  TrailingBytes,    // bytes after the model hash
  BadMagic,         // not a run-time weights file
  WrongVersion,     // blob or weights format version this build does not read
  ShapeMismatch,    // layer count or a layer shape differs from the network spec
  BadQuantization,  // a zero point, multiplier or shift out of range (check_layer)
  HashMismatch,     // the stored model hash is not the hash of the stored arrays
  BufferTooSmall,   // writer: the output buffer cannot hold the blob
};

constexpr const char* blob_status_name(BlobStatus s) {
  switch (s) {
    case BlobStatus::Ok: return "ok";
    case BlobStatus::Truncated: return "truncated";
    case BlobStatus::TrailingBytes: return "trailing bytes after the model hash";
    case BlobStatus::BadMagic: return "bad magic (not a CFNQMDL1 run-time weights file)";
    case BlobStatus::WrongVersion: return "wrong blob or weights format version";
    case BlobStatus::ShapeMismatch: return "layer count or layer shape differs from the network spec";
    case BlobStatus::BadQuantization: return "a zero point, multiplier or shift is out of range";
    case BlobStatus::HashMismatch: return "model hash does not match the arrays";
    case BlobStatus::BufferTooSmall: return "output buffer too small";
  }
  return "unknown";
}

template <std::size_t N>
constexpr std::size_t total_weights(const std::array<spec::Layer, N>& layers) {
  std::size_t n = 0;
  for (const spec::Layer& l : layers) n += static_cast<std::size_t>(l.weight_count());
  return n;
}
template <std::size_t N>
constexpr std::size_t total_channels(const std::array<spec::Layer, N>& layers) {
  std::size_t n = 0;
  for (const spec::Layer& l : layers) n += static_cast<std::size_t>(l.out_c);
  return n;
}
// Per-input conversions a network carries: one per input for the CFN, none for perception
// (its input is the camera frame). The largest a blob may hold.
constexpr std::size_t kMaxBlobInputs = static_cast<std::size_t>(spec::cfn_net::kInputs);
template <std::size_t N>
constexpr std::size_t blob_inputs(const std::array<spec::Layer, N>& layers) {
  return N > 0 && layers[0].op == spec::Op::Dense && static_cast<std::size_t>(layers[0].in_size()) <= kMaxBlobInputs
             ? static_cast<std::size_t>(layers[0].in_size())
             : 0;
}
template <std::size_t N>
constexpr std::size_t blob_bytes(const std::array<spec::Layer, N>& layers) {
  return 8 + 3 * 4 + N * 9 * 4 + N * 2 * 4 + total_weights(layers) + 3 * 4 * total_channels(layers) + 6 * 4 + 4 +
         3 * 4 * blob_inputs(layers) + 8;
}

// The arrays a QuantizedModel points into. Place it in static storage (it is large).
template <std::size_t N, std::size_t Weights, std::size_t Channels>
struct ModelStorage {
  std::array<int8_t, Weights> weights;
  std::array<int32_t, Channels> bias, multiplier, shift;
  std::array<InputQuantization, kMaxBlobInputs> inputs;
  QuantizedModel<N> model;
};

using PerceptionStorage = ModelStorage<spec::perception::kLayers.size(), total_weights(spec::perception::kLayers),
                                       total_channels(spec::perception::kLayers)>;
using CfnStorage = ModelStorage<spec::cfn_net::kLayers.size(), total_weights(spec::cfn_net::kLayers),
                                total_channels(spec::cfn_net::kLayers)>;
constexpr std::size_t kPerceptionBlobBytes = blob_bytes(spec::perception::kLayers);
constexpr std::size_t kCfnBlobBytes = blob_bytes(spec::cfn_net::kLayers);

namespace blob_detail {

class Writer {
 public:
  Writer(uint8_t* out, std::size_t capacity) : out_(out), cap_(capacity) {}
  void u8(uint8_t v) {
    if (pos_ < cap_) out_[pos_] = v;
    ++pos_;
  }
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<uint8_t>(v >> (8 * i)));
  }
  void i32(int32_t v) { u32(static_cast<uint32_t>(v)); }
  void u64(uint64_t v) {
    for (int i = 0; i < 8; ++i) u8(static_cast<uint8_t>(v >> (8 * i)));
  }
  std::size_t size() const { return pos_; }
  bool fits() const { return pos_ <= cap_; }

 private:
  uint8_t* out_;
  std::size_t cap_, pos_ = 0;
};

class Reader {
 public:
  Reader(const uint8_t* data, std::size_t size) : p_(data), size_(size) {}
  bool ok() const { return ok_; }
  std::size_t remaining() const { return ok_ ? size_ - pos_ : 0; }
  uint8_t u8() {
    if (pos_ >= size_) {
      ok_ = false;
      return 0;
    }
    return p_[pos_++];
  }
  uint32_t u32() {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(u8()) << (8 * i);
    return v;
  }
  int32_t i32() { return static_cast<int32_t>(u32()); }
  uint64_t u64() {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(u8()) << (8 * i);
    return v;
  }

 private:
  const uint8_t* p_;
  std::size_t size_, pos_ = 0;
  bool ok_ = true;
};

inline void write_io(Writer& w, const IoQuantization& io) {
  w.i32(io.input_zero_point);
  w.i32(io.input_multiplier);
  w.i32(io.input_shift);
  w.i32(io.output_zero_point);
  w.i32(io.output_multiplier);
  w.i32(io.output_shift);
}
inline IoQuantization read_io(Reader& r) {
  IoQuantization io{};
  io.input_zero_point = r.i32();
  io.input_multiplier = r.i32();
  io.input_shift = r.i32();
  io.output_zero_point = r.i32();
  io.output_multiplier = r.i32();
  io.output_shift = r.i32();
  return io;
}

}  // namespace blob_detail

// Writes `model` (checked against `layers`) into out[0, capacity). Returns the blob size, or 0
// with *status = BufferTooSmall / ShapeMismatch.
template <std::size_t N>
std::size_t write_model_blob(const std::array<spec::Layer, N>& layers, const QuantizedModel<N>& model, uint8_t* out,
                             std::size_t capacity, BlobStatus* status) {
  blob_detail::Writer w(out, capacity);
  for (uint8_t b : kBlobMagic) w.u8(b);
  w.u32(kBlobVersion);
  w.u32(model.format_version);
  w.u32(static_cast<uint32_t>(N));
  for (const spec::Layer& l : layers) {
    const int32_t f[9] = {static_cast<int32_t>(l.op), l.in_h, l.in_w, l.in_c, l.out_c, l.kernel, l.stride, l.pad,
                          l.relu ? 1 : 0};
    for (int32_t v : f) w.i32(v);
  }
  for (std::size_t i = 0; i < N; ++i) {
    const QuantizedLayer& q = model.layers[i];
    if (q.weights == nullptr || q.bias == nullptr || q.multiplier == nullptr || q.shift == nullptr) {
      *status = BlobStatus::ShapeMismatch;
      return 0;
    }
    w.i32(q.input_zero_point);
    w.i32(q.output_zero_point);
    for (int32_t k = 0; k < layers[i].weight_count(); ++k) w.u8(static_cast<uint8_t>(q.weights[k]));
    for (int32_t c = 0; c < layers[i].out_c; ++c) w.i32(q.bias[c]);
    for (int32_t c = 0; c < layers[i].out_c; ++c) w.i32(q.multiplier[c]);
    for (int32_t c = 0; c < layers[i].out_c; ++c) w.i32(q.shift[c]);
  }
  blob_detail::write_io(w, model.io);
  if (model.input_count < 0 || static_cast<std::size_t>(model.input_count) > kMaxBlobInputs ||
      (model.input_count > 0 && model.inputs == nullptr)) {
    *status = BlobStatus::ShapeMismatch;
    return 0;
  }
  w.u32(static_cast<uint32_t>(model.input_count));
  for (int32_t i = 0; i < model.input_count; ++i) {
    w.i32(model.inputs[i].zero_point);
    w.i32(model.inputs[i].multiplier);
    w.i32(model.inputs[i].shift);
  }
  w.u64(model.model_hash);
  if (!w.fits()) {
    *status = BlobStatus::BufferTooSmall;
    return 0;
  }
  *status = BlobStatus::Ok;
  return w.size();
}

// Reads a blob into `storage` and points storage.model into it. On any status but Ok the
// model must not be used (its pointers are null).
template <std::size_t N, std::size_t Weights, std::size_t Channels>
BlobStatus read_model_blob(const std::array<spec::Layer, N>& layers, const uint8_t* data, std::size_t size,
                           ModelStorage<N, Weights, Channels>& storage) {
  if (total_weights(layers) != Weights || total_channels(layers) != Channels) return BlobStatus::ShapeMismatch;
  storage.model = QuantizedModel<N>{};
  blob_detail::Reader r(data, size);
  for (uint8_t b : kBlobMagic) {
    const uint8_t got = r.u8();
    if (!r.ok()) return BlobStatus::Truncated;
    if (got != b) return BlobStatus::BadMagic;
  }
  const uint32_t blob_version = r.u32();
  const uint32_t weights_version = r.u32();
  if (!r.ok()) return BlobStatus::Truncated;
  if (blob_version != kBlobVersion || weights_version != kWeightsFormatVersion) return BlobStatus::WrongVersion;
  if (r.u32() != N) return r.ok() ? BlobStatus::ShapeMismatch : BlobStatus::Truncated;
  for (const spec::Layer& l : layers) {
    const int32_t f[9] = {static_cast<int32_t>(l.op), l.in_h, l.in_w, l.in_c, l.out_c, l.kernel, l.stride, l.pad,
                          l.relu ? 1 : 0};
    for (int32_t v : f) {
      const int32_t got = r.i32();
      if (!r.ok()) return BlobStatus::Truncated;
      if (got != v) return BlobStatus::ShapeMismatch;
    }
  }
  QuantizedModel<N> m{};
  std::size_t wpos = 0, cpos = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const spec::Layer& l = layers[i];
    QuantizedLayer& q = m.layers[i];
    q.input_zero_point = r.i32();
    q.output_zero_point = r.i32();
    const std::size_t wc = static_cast<std::size_t>(l.weight_count()), oc = static_cast<std::size_t>(l.out_c);
    for (std::size_t k = 0; k < wc; ++k) storage.weights[wpos + k] = static_cast<int8_t>(r.u8());
    for (std::size_t c = 0; c < oc; ++c) storage.bias[cpos + c] = r.i32();
    for (std::size_t c = 0; c < oc; ++c) storage.multiplier[cpos + c] = r.i32();
    for (std::size_t c = 0; c < oc; ++c) storage.shift[cpos + c] = r.i32();
    if (!r.ok()) return BlobStatus::Truncated;
    q.weights = storage.weights.data() + wpos;
    q.bias = storage.bias.data() + cpos;
    q.multiplier = storage.multiplier.data() + cpos;
    q.shift = storage.shift.data() + cpos;
    if (check_layer(l, q) != Status::Ok) return BlobStatus::BadQuantization;
    wpos += wc;
    cpos += oc;
  }
  m.io = blob_detail::read_io(r);
  const uint32_t input_count = r.u32();
  if (!r.ok()) return BlobStatus::Truncated;
  // None, or exactly one per input of the first layer (and never more than the storage holds).
  if (input_count != 0 && (input_count != static_cast<uint32_t>(layers[0].in_size()) || input_count > kMaxBlobInputs))
    return BlobStatus::ShapeMismatch;
  for (uint32_t i = 0; i < input_count; ++i) {
    storage.inputs[i].zero_point = r.i32();
    storage.inputs[i].multiplier = r.i32();
    storage.inputs[i].shift = r.i32();
  }
  m.inputs = input_count > 0 ? storage.inputs.data() : nullptr;
  m.input_count = static_cast<int32_t>(input_count);
  m.model_hash = r.u64();
  m.format_version = weights_version;
  if (!r.ok()) return BlobStatus::Truncated;
  if (r.remaining() != 0) return BlobStatus::TrailingBytes;
  if (compute_model_hash(layers, m) != m.model_hash) return BlobStatus::HashMismatch;
  storage.model = m;
  return BlobStatus::Ok;
}

}  // namespace cfn::nn
