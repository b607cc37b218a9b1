#include "firmware/core/nn/kernels.hpp"

namespace cfn::nn {
namespace {

constexpr int32_t kInt8Min = -128;
constexpr int32_t kInt8Max = 127;

bool dimension_ok(int32_t d) { return d > 0 && d <= kMaxDimension; }
bool zero_point_ok(int32_t zp) { return zp >= kInt8Min && zp <= kInt8Max; }

// Adds the bias after the products so that a huge bias saturates instead of wrapping; the
// products alone stay far from overflow (|sum| <= in_c * k * k * 127 * 255 < 2^31 for every
// layer within kMaxDimension of the spec).
int32_t add_saturating(int32_t a, int32_t b) {
  const int64_t s = int64_t{a} + int64_t{b};
  if (s > std::numeric_limits<int32_t>::max()) return std::numeric_limits<int32_t>::max();
  if (s < std::numeric_limits<int32_t>::min()) return std::numeric_limits<int32_t>::min();
  return static_cast<int32_t>(s);
}

int8_t to_output(int32_t acc, const QuantizedLayer& q, int32_t channel, int32_t activation_min) {
  int32_t v = requantize(acc, q.multiplier[channel], q.shift[channel]);
  // Adding the zero point cannot overflow: |v| <= 2^31 - 1 only when acc is huge, so clamp
  // v first to a range where the sum is exact.
  if (v > 1024) v = 1024;
  if (v < -1024) v = -1024;
  v += q.output_zero_point;
  if (v < activation_min) v = activation_min;
  if (v > kInt8Max) v = kInt8Max;
  return static_cast<int8_t>(v);
}

}  // namespace

Status check_layer(const spec::Layer& layer, const QuantizedLayer& q) {
  if (q.weights == nullptr || q.bias == nullptr || q.multiplier == nullptr || q.shift == nullptr) {
    return Status::NullPointer;
  }
  if (!dimension_ok(layer.in_h) || !dimension_ok(layer.in_w) || !dimension_ok(layer.in_c) ||
      !dimension_ok(layer.out_c) || !dimension_ok(layer.kernel) || !dimension_ok(layer.stride) ||
      layer.pad < 0 || layer.pad >= layer.kernel) {
    return Status::BadShape;
  }
  if (layer.op == spec::Op::Dense &&
      (layer.in_h != 1 || layer.in_w != 1 || layer.kernel != 1 || layer.pad != 0)) {
    return Status::BadShape;
  }
  if (layer.op == spec::Op::Conv2d && (layer.out_h() <= 0 || layer.out_w() <= 0)) {
    return Status::BadShape;
  }
  if (!zero_point_ok(q.input_zero_point) || !zero_point_ok(q.output_zero_point)) {
    return Status::BadQuantization;
  }
  for (int32_t c = 0; c < layer.out_c; ++c) {
    if (q.shift[c] < kMinShift || q.shift[c] > kMaxShift) return Status::BadQuantization;
  }
  return Status::Ok;
}

Status conv2d(const spec::Layer& layer, const QuantizedLayer& q, const int8_t* in, int8_t* out) {
  if (in == nullptr || out == nullptr) return Status::NullPointer;
  if (layer.op != spec::Op::Conv2d) return Status::BadShape;
  const Status s = check_layer(layer, q);
  if (s != Status::Ok) return s;

  const int32_t out_h = layer.out_h();
  const int32_t out_w = layer.out_w();
  const int32_t k = layer.kernel;
  const int32_t in_c = layer.in_c;
  const int32_t input_offset = -q.input_zero_point;
  const int32_t activation_min = layer.relu ? q.output_zero_point : kInt8Min;
  int8_t* dst = out;
  for (int32_t oy = 0; oy < out_h; ++oy) {
    const int32_t y0 = oy * layer.stride - layer.pad;
    for (int32_t ox = 0; ox < out_w; ++ox) {
      const int32_t x0 = ox * layer.stride - layer.pad;
      // Clip the kernel window to the image: a padded tap is the input zero point, whose
      // contribution (zp + input_offset) * w is exactly 0, so it is skipped.
      const int32_t ky_begin = y0 < 0 ? -y0 : 0;
      const int32_t ky_end = (y0 + k > layer.in_h) ? layer.in_h - y0 : k;
      const int32_t kx_begin = x0 < 0 ? -x0 : 0;
      const int32_t kx_end = (x0 + k > layer.in_w) ? layer.in_w - x0 : k;
      for (int32_t oc = 0; oc < layer.out_c; ++oc) {
        const int8_t* filter = q.weights + static_cast<std::size_t>(oc) * static_cast<std::size_t>(k * k * in_c);
        int32_t acc = 0;
        for (int32_t ky = ky_begin; ky < ky_end; ++ky) {
          // base may be negative (x0 < 0); base + i is not, for i from kx_begin * in_c.
          const int32_t base = ((y0 + ky) * layer.in_w + x0) * in_c;
          const int8_t* wrow = filter + static_cast<std::size_t>(ky * k * in_c);
          for (int32_t i = kx_begin * in_c; i < kx_end * in_c; ++i) {
            acc += (int32_t{in[base + i]} + input_offset) * int32_t{wrow[i]};
          }
        }
        *dst++ = to_output(add_saturating(acc, q.bias[oc]), q, oc, activation_min);
      }
    }
  }
  return Status::Ok;
}

Status dense(const spec::Layer& layer, const QuantizedLayer& q, const int8_t* in, int8_t* out) {
  if (in == nullptr || out == nullptr) return Status::NullPointer;
  if (layer.op != spec::Op::Dense) return Status::BadShape;
  const Status s = check_layer(layer, q);
  if (s != Status::Ok) return s;

  const int32_t n = layer.in_c;
  const int32_t input_offset = -q.input_zero_point;
  const int32_t activation_min = layer.relu ? q.output_zero_point : kInt8Min;
  const int8_t* w = q.weights;
  for (int32_t o = 0; o < layer.out_c; ++o) {
    int32_t acc = 0;
    for (int32_t i = 0; i < n; ++i) acc += (int32_t{in[i]} + input_offset) * int32_t{w[i]};
    w += n;
    out[o] = to_output(add_saturating(acc, q.bias[o]), q, o, activation_min);
  }
  return Status::Ok;
}

void relu(int8_t* data, int32_t count, int32_t zero_point) {
  if (data == nullptr) return;
  const int8_t floor = static_cast<int8_t>(zero_point < kInt8Min ? kInt8Min : (zero_point > kInt8Max ? kInt8Max : zero_point));
  for (int32_t i = 0; i < count; ++i) {
    if (data[i] < floor) data[i] = floor;
  }
}

Status run_layer(const spec::Layer& layer, const QuantizedLayer& q, const int8_t* in, int8_t* out) {
  switch (layer.op) {
    case spec::Op::Conv2d: return conv2d(layer, q, in, out);
    case spec::Op::Dense: return dense(layer, q, in, out);
  }
  return Status::BadShape;
}

}  // namespace cfn::nn
