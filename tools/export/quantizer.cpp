#include "tools/export/quantizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tools/export/float_forward.hpp"

namespace cfn::exporter {

QuantizedMultiplier quantize_multiplier(double m) {
  if (!std::isfinite(m) || m < 0) throw ModelError("requantization multiplier " + std::to_string(m) + " is not finite and >= 0");
  if (m == 0) return {};
  int exponent = 0;
  const double mantissa = std::frexp(m, &exponent);  // m = mantissa * 2^exponent, mantissa in [0.5, 1)
  long long q = std::llround(mantissa * 2147483648.0);
  if (q == (1LL << 31)) {  // rounding reached 1.0: renormalise
    q /= 2;
    ++exponent;
  }
  if (exponent < -31) return {};  // below 2^-32: any int32 accumulator maps to 0 anyway
  if (exponent > 30) throw ModelError("requantization multiplier " + std::to_string(m) + " needs a left shift > 30");
  return {static_cast<int32_t>(q), exponent};
}

TensorQuantization activation_quantization(double lo, double hi) {
  lo = std::min(lo, 0.0);
  hi = std::max(hi, 0.0);
  TensorQuantization t;
  if (hi - lo <= 0) return t;  // all zeros: any scale represents it exactly
  t.scale = (hi - lo) / 255.0;
  const long long zp = std::llround(-128.0 - lo / t.scale);
  t.zero_point = static_cast<int32_t>(std::clamp<long long>(zp, -128, 127));
  return t;
}

namespace {

int8_t quantize_value(double real, const TensorQuantization& t) {
  const long long q = std::llround(real / t.scale) + t.zero_point;
  return static_cast<int8_t>(std::clamp<long long>(q, -128, 127));
}

}  // namespace

QuantizedNetwork quantize(const learn::NetworkWeights& net, const std::vector<std::vector<float>>& calibration,
                          InputKind input_kind, const std::vector<TensorQuantization>& fixed_inputs) {
  validate(net);
  if (calibration.empty()) throw ModelError("network '" + net.name + "': the calibration set is empty");

  const std::size_t n_layers = net.layers.size();
  std::vector<double> lo(n_layers, 0.0), hi(n_layers, 0.0);
  const std::size_t n_in = calibration.front().size();
  std::vector<double> in_lo(n_in, 0.0), in_hi(n_in, 0.0);
  for (const auto& x : calibration) {
    const auto outs = forward_all(net, x);
    for (std::size_t j = 0; j < x.size() && j < n_in; ++j) {
      in_lo[j] = std::min(in_lo[j], double{x[j]});
      in_hi[j] = std::max(in_hi[j], double{x[j]});
    }
    for (std::size_t i = 0; i < n_layers; ++i)
      for (float v : outs[i]) {
        lo[i] = std::min(lo[i], double{v});
        hi[i] = std::max(hi[i], double{v});
      }
  }

  QuantizedNetwork q;
  q.name = net.name;
  q.calibration_count = static_cast<int>(calibration.size());
  // Per-input scales s_j (Calibrated), folded into layer 0's weights.
  std::vector<double> fold(n_in, 1.0);
  if (input_kind == InputKind::CameraFrame) {
    q.input = {1.0 / 255.0, -128};
  } else {
    if (net.layers.front().kind != learn::LayerKind::Dense) {
      throw ModelError("network '" + net.name + "': per-input quantization needs a dense first layer");
    }
    q.input = {1.0, 0};
    for (std::size_t j = 0; j < n_in; ++j) {
      InputChannel ch;
      ch.quant = j < fixed_inputs.size() ? fixed_inputs[j] : activation_quantization(in_lo[j], in_hi[j]);
      ch.from_q16 = quantize_multiplier(1.0 / (65536.0 * ch.quant.scale));
      fold[j] = ch.quant.scale;
      q.inputs.push_back(ch);
    }
  }

  TensorQuantization in_t = q.input;
  for (std::size_t i = 0; i < n_layers; ++i) {
    const auto& l = net.layers[i];
    QuantizedLayerData d;
    d.shape = to_spec(l);
    d.input = in_t;
    d.output = activation_quantization(lo[i], hi[i]);
    const int out_c = d.shape.out_c;
    const std::size_t per_channel = static_cast<std::size_t>(d.shape.weight_count() / out_c);
    d.weights.resize(l.weights.size());
    // The largest |sum of products| an accumulator can reach; the bias is clamped so that
    // products + bias never leave int32 (the firmware also saturates the addition).
    const double acc_bound = static_cast<double>(per_channel) * 127.0 * 255.0;
    const double bias_limit = 2147483647.0 - acc_bound;
    const bool folded = i == 0 && !q.inputs.empty();
    if (folded && per_channel != q.inputs.size()) {
      throw ModelError("network '" + net.name + "': layer 0 reads " + std::to_string(per_channel) +
                       " inputs, the calibration inputs have " + std::to_string(q.inputs.size()));
    }
    for (int c = 0; c < out_c; ++c) {
      // Layer 0 with per-input scales: the weight on input j is w * s_j (the int8 input is x_j / s_j).
      auto weight = [&](std::size_t j) { return double{l.weights[c * per_channel + j]} * (folded ? fold[j] : 1.0); };
      double max_abs = 0;
      for (std::size_t j = 0; j < per_channel; ++j) max_abs = std::max(max_abs, std::fabs(weight(j)));
      const double ws = max_abs > 0 ? max_abs / 127.0 : 1.0;
      d.weight_scale.push_back(ws);
      long long zero_point_sum = 0;  // sum_j wq[c][j] * zp_j, taken off the bias (exact, integer)
      for (std::size_t j = 0; j < per_channel; ++j) {
        const long long w = std::clamp<long long>(std::llround(weight(j) / ws), -127, 127);
        d.weights[c * per_channel + j] = static_cast<int8_t>(w);
        if (folded) zero_point_sum += w * q.inputs[j].quant.zero_point;
      }
      const double bias_scale = in_t.scale * ws;
      const double b = std::clamp(std::round(double{l.bias[c]} / bias_scale) - static_cast<double>(zero_point_sum),
                                  -bias_limit, bias_limit);
      d.bias.push_back(static_cast<int32_t>(b));
      const QuantizedMultiplier m = quantize_multiplier(bias_scale / d.output.scale);
      d.multiplier.push_back(m.multiplier);
      d.shift.push_back(m.shift);
    }
    in_t = d.output;
    q.layers.push_back(std::move(d));
  }
  q.output = in_t;
  // With per-input scales the conversion is per input (q.inputs); the tensor-wide one is unused.
  if (q.inputs.empty()) q.input_from_q16 = quantize_multiplier(1.0 / (65536.0 * q.input.scale));
  q.output_to_q16 = quantize_multiplier(q.output.scale * 65536.0);
  return q;
}

QuantizedEnd2End quantize_end2end(const learn::NetworkWeights& net, std::size_t trunk_layers,
                                  const std::vector<std::vector<float>>& calibration) {
  if (trunk_layers == 0 || trunk_layers >= net.layers.size()) {
    throw ModelError("network '" + net.name + "': " + std::to_string(trunk_layers) + " trunk layers of " +
                     std::to_string(net.layers.size()));
  }
  if (calibration.empty()) throw ModelError("network '" + net.name + "': the calibration set is empty");
  learn::NetworkWeights trunk, head;
  trunk.name = net.name + ".trunk";
  head.name = net.name + ".head";
  trunk.layers.assign(net.layers.begin(), net.layers.begin() + static_cast<long>(trunk_layers));
  head.layers.assign(net.layers.begin() + static_cast<long>(trunk_layers), net.layers.end());
  validate(trunk);
  const std::size_t frame = static_cast<std::size_t>(to_spec(trunk.layers.front()).in_size());
  std::vector<std::vector<float>> frames, joined;
  for (const auto& row : calibration) {
    if (row.size() <= frame) {
      throw ModelError("network '" + net.name + "': a calibration row has " + std::to_string(row.size()) +
                       " values, the trunk alone reads " + std::to_string(frame));
    }
    frames.emplace_back(row.begin(), row.begin() + static_cast<long>(frame));
    std::vector<float> j = forward(trunk, frames.back());
    j.insert(j.end(), row.begin() + static_cast<long>(frame), row.end());
    joined.push_back(std::move(j));
  }
  QuantizedEnd2End q;
  q.trunk = quantize(trunk, frames, InputKind::CameraFrame);
  const std::size_t trunk_out = static_cast<std::size_t>(q.trunk.layers.back().shape.out_size());
  q.head = quantize(head, joined, InputKind::Calibrated, std::vector<TensorQuantization>(trunk_out, q.trunk.output));
  return q;
}

std::vector<int8_t> quantize_input(const QuantizedNetwork& q, const std::vector<float>& input) {
  std::vector<int8_t> out;
  out.reserve(input.size());
  for (std::size_t j = 0; j < input.size(); ++j) {
    out.push_back(quantize_value(input[j], j < q.inputs.size() ? q.inputs[j].quant : q.input));
  }
  return out;
}

std::vector<double> dequantize_output(const QuantizedNetwork& q, const std::vector<int8_t>& output) {
  std::vector<double> out;
  out.reserve(output.size());
  for (int8_t v : output) out.push_back(q.output.scale * (int{v} - q.output.zero_point));
  return out;
}

namespace {
struct Fnv {
  uint64_t h = 14695981039346656037ULL;
  void byte(uint8_t b) {
    h ^= b;
    h *= 1099511628211ULL;
  }
  void i32(int32_t v) {
    const uint32_t u = static_cast<uint32_t>(v);
    byte(u & 0xFF); byte((u >> 8) & 0xFF); byte((u >> 16) & 0xFF); byte((u >> 24) & 0xFF);
  }
};
}  // namespace

uint64_t model_hash(const QuantizedNetwork& q) {
  Fnv f;
  for (const auto& l : q.layers) {
    for (int8_t w : l.weights) f.byte(static_cast<uint8_t>(w));
    for (int32_t v : l.bias) f.i32(v);
    for (int32_t v : l.multiplier) f.i32(v);
    for (int32_t v : l.shift) f.i32(v);
    f.i32(l.input.zero_point);
    f.i32(l.output.zero_point);
  }
  f.i32(q.input.zero_point);
  f.i32(q.input_from_q16.multiplier);
  f.i32(q.input_from_q16.shift);
  f.i32(q.output.zero_point);
  f.i32(q.output_to_q16.multiplier);
  f.i32(q.output_to_q16.shift);
  for (const auto& in : q.inputs) {
    f.i32(in.quant.zero_point);
    f.i32(in.from_q16.multiplier);
    f.i32(in.from_q16.shift);
  }
  return f.h;
}

}  // namespace cfn::exporter
