#include "tools/export/int8_reference.hpp"

#include <algorithm>
#include <limits>
#include <string>

#include "tools/export/float_forward.hpp"

namespace cfn::exporter {
namespace {

constexpr int64_t kI32Min = std::numeric_limits<int32_t>::min();
constexpr int64_t kI32Max = std::numeric_limits<int32_t>::max();

int64_t clamp64(int64_t v, int64_t lo, int64_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

// Floor division by a positive power of two, without relying on >> of negative numbers.
int64_t floor_div_pow2(int64_t v, int e) {
  const int64_t d = int64_t{1} << e;
  int64_t q = v / d;
  if (v % d != 0 && v < 0) --q;
  return q;
}

}  // namespace

int32_t reference_high_mul(int32_t a, int32_t b) {
  if (a == kI32Min && b == kI32Min) return static_cast<int32_t>(kI32Max);
  const int64_t ab = int64_t{a} * b;
  return static_cast<int32_t>(floor_div_pow2(ab + (int64_t{1} << 30), 31));
}

int32_t reference_divide_by_pot(int32_t x, int exponent) {
  if (exponent == 0) return x;
  const int64_t magnitude = x < 0 ? -int64_t{x} : int64_t{x};
  const int64_t rounded = (magnitude + (int64_t{1} << (exponent - 1))) / (int64_t{1} << exponent);
  return static_cast<int32_t>(x < 0 ? -rounded : rounded);
}

int32_t reference_requantize(int32_t acc, int32_t multiplier, int32_t shift) {
  int64_t v = acc;
  if (shift > 0) v = clamp64(v * (int64_t{1} << shift), kI32Min, kI32Max);
  const int32_t high = reference_high_mul(static_cast<int32_t>(v), multiplier);
  return shift < 0 ? reference_divide_by_pot(high, -shift) : high;
}

std::vector<int8_t> reference_layer(const QuantizedLayerData& layer, const std::vector<int8_t>& input) {
  const spec::Layer& s = layer.shape;
  if (input.size() != static_cast<std::size_t>(s.in_size())) {
    throw ModelError("reference_layer: input has " + std::to_string(input.size()) + " values, the layer reads " +
                     std::to_string(s.in_size()));
  }
  const int out_h = s.out_h(), out_w = s.out_w();
  std::vector<int8_t> out(static_cast<std::size_t>(s.out_size()));
  const int64_t zp_in = layer.input.zero_point;
  // Read the input as a padded image: outside the image every channel holds the zero point.
  auto at = [&](int y, int x, int c) -> int64_t {
    if (y < 0 || y >= s.in_h || x < 0 || x >= s.in_w) return zp_in;
    return input[(static_cast<std::size_t>(y) * s.in_w + x) * s.in_c + c];
  };
  for (int oy = 0; oy < out_h; ++oy)
    for (int ox = 0; ox < out_w; ++ox)
      for (int oc = 0; oc < s.out_c; ++oc) {
        int64_t sum = 0;
        for (int ky = 0; ky < s.kernel; ++ky)
          for (int kx = 0; kx < s.kernel; ++kx)
            for (int ic = 0; ic < s.in_c; ++ic) {
              const int64_t w = layer.weights[((static_cast<std::size_t>(oc) * s.kernel + ky) * s.kernel + kx) * s.in_c + ic];
              sum += (at(oy * s.stride - s.pad + ky, ox * s.stride - s.pad + kx, ic) - zp_in) * w;
            }
        const int64_t acc = clamp64(sum + layer.bias[oc], kI32Min, kI32Max);
        int64_t v = reference_requantize(static_cast<int32_t>(acc), layer.multiplier[oc], layer.shift[oc]);
        v += layer.output.zero_point;
        const int64_t lo = s.relu ? std::max<int64_t>(-128, layer.output.zero_point) : -128;
        out[(static_cast<std::size_t>(oy) * out_w + ox) * s.out_c + oc] = static_cast<int8_t>(clamp64(v, lo, 127));
      }
  return out;
}

std::vector<int8_t> reference_network(const QuantizedNetwork& net, const std::vector<int8_t>& input) {
  std::vector<int8_t> x = input;
  for (const auto& l : net.layers) x = reference_layer(l, x);
  return x;
}

int8_t reference_quantize_q16(const QuantizedNetwork& net, int index, int32_t raw_q16) {
  if (index < 0 || static_cast<std::size_t>(index) >= net.inputs.size()) {
    throw ModelError("reference_quantize_q16: network '" + net.name + "' has " + std::to_string(net.inputs.size()) +
                     " per-input quantizations, asked for input " + std::to_string(index));
  }
  const InputChannel& ch = net.inputs[static_cast<std::size_t>(index)];
  const int64_t v = int64_t{reference_requantize(raw_q16, ch.from_q16.multiplier, ch.from_q16.shift)} +
                    ch.quant.zero_point;
  return static_cast<int8_t>(clamp64(v, -128, 127));
}

int32_t reference_dequantize_q16(const QuantizedNetwork& net, int8_t q) {
  return reference_requantize(int32_t{q} - net.output.zero_point, net.output_to_q16.multiplier, net.output_to_q16.shift);
}

}  // namespace cfn::exporter
