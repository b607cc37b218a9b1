// int8 inference kernels of the flight controller (CMSIS-NN style, written for this project).
//
// Quantization scheme (the TFLite int8 scheme, see docs/nn-int8.md):
//  - real = scale * (q - zero_point); activations int8 asymmetric, one scale per tensor;
//  - weights int8 symmetric per output channel (zero point 0, range [-127, 127]);
//  - bias int32 with scale input_scale * weight_scale[c], zero point 0;
//  - the int32 accumulator is brought to the output scale by a Q31 multiplier and a shift per
//    output channel: requantize() below, rounding defined bit for bit;
//  - fused ReLU = clamp at the output zero point.
// Tensors are HWC (channel fastest); convolution weights OHWI, dense weights [out][in].
// Memory is caller-owned: no kernel allocates, every loop is bounded by the layer shape, and
// shapes are checked before any work (a bad layer returns a Status, nothing is written).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "shared/nn/network_spec.hpp"

namespace cfn::nn {

enum class Status : uint8_t {
  Ok,
  NullPointer,        // a tensor or parameter pointer is null
  BadShape,           // a dimension is not positive or exceeds kMaxDimension, or the int32
                      // accumulator could overflow (taps * max|x - zp| * 128 > INT32_MAX)
  ShapeMismatch,      // layer i does not read what layer i-1 wrote
  ArenaTooSmall,      // an activation does not fit one arena buffer
  BadQuantization,    // a shift outside [kMinShift, kMaxShift] or a zero point outside int8
};

// Bounds that make every loop bounded and every index fit int32.
constexpr int32_t kMaxDimension = 4096;
constexpr int32_t kMaxShift = 30;   // left shift (effective scale >= 1)
constexpr int32_t kMinShift = -31;  // right shift

// Constants of one quantized layer, all owned by the caller (normally firmware/weights).
struct QuantizedLayer {
  const int8_t* weights;      // conv OHWI [out_c][k][k][in_c]; dense [out_c][in_c]
  const int32_t* bias;        // [out_c], scale input_scale * weight_scale[c]
  const int32_t* multiplier;  // [out_c], Q31 in [2^30, 2^31) (or 0 for a dead channel)
  const int32_t* shift;       // [out_c], > 0 shifts left, < 0 shifts right
  int32_t input_zero_point;   // of the input tensor, in [-128, 127]
  int32_t output_zero_point;  // of the output tensor, in [-128, 127]
};

// gemmlowp's SaturatingRoundingDoublingHighMul: round(a * b / 2^31) with ties toward +inf
// (the same value as CMSIS-NN's (a * b + 2^30) >> 31); the single overflow case
// (INT32_MIN * INT32_MIN) saturates.
constexpr int32_t saturating_rounding_doubling_high_mul(int32_t a, int32_t b) {
  if (a == std::numeric_limits<int32_t>::min() && b == std::numeric_limits<int32_t>::min()) {
    return std::numeric_limits<int32_t>::max();
  }
  const int64_t ab = int64_t{a} * int64_t{b};  // one SMULL on the M7
  const int64_t v = ab + (ab >= 0 ? (int64_t{1} << 30) : (int64_t{1} - (int64_t{1} << 30)));
  // v / 2^31 truncated toward zero, as shifts (a negative v is biased to round up).
  return static_cast<int32_t>(v >= 0 ? (v >> 31) : ((v + ((int64_t{1} << 31) - 1)) >> 31));
}

// gemmlowp's RoundingDivideByPOT: x / 2^exponent rounded to nearest, ties away from zero.
// exponent in [0, 31]. 32-bit arithmetic only.
constexpr int32_t rounding_divide_by_pot(int32_t x, int32_t exponent) {
  const uint32_t mask = (uint32_t{1} << static_cast<uint32_t>(exponent)) - 1U;
  const uint32_t remainder = static_cast<uint32_t>(x) & mask;
  const uint32_t threshold = (mask >> 1) + (x < 0 ? 1U : 0U);
  return (x >> exponent) + (remainder > threshold ? 1 : 0);
}

// acc * multiplier * 2^shift / 2^31 with the TFLite double rounding: first the saturating
// left shift (shift > 0), then the rounding high multiply, then the rounding right shift
// (shift < 0). The left shift saturates at the int32 range instead of overflowing.
constexpr int32_t requantize(int32_t acc, int32_t multiplier, int32_t shift) {
  int32_t x = acc;
  if (shift > 0) {
    const int32_t hi = std::numeric_limits<int32_t>::max() >> shift;
    const int32_t lo = std::numeric_limits<int32_t>::min() >> shift;
    if (x > hi) {
      x = std::numeric_limits<int32_t>::max();
    } else if (x < lo) {
      x = std::numeric_limits<int32_t>::min();
    } else {
      x = static_cast<int32_t>(static_cast<uint32_t>(x) << static_cast<uint32_t>(shift));
    }
  }
  return rounding_divide_by_pot(saturating_rounding_doubling_high_mul(x, multiplier), shift > 0 ? 0 : -shift);
}

// Checks a layer's shape and quantization constants (the "Prepare" step).
Status check_layer(const spec::Layer& layer, const QuantizedLayer& q);

// Convolution (square kernel, stride, padding with the input zero point) + optional ReLU.
// in: HWC [in_h][in_w][in_c]; out: HWC [out_h][out_w][out_c]. in and out must not overlap.
Status conv2d(const spec::Layer& layer, const QuantizedLayer& q, const int8_t* in, int8_t* out);

// Fully connected layer + optional ReLU. in: [in_c]; out: [out_c]. Must not overlap.
Status dense(const spec::Layer& layer, const QuantizedLayer& q, const int8_t* in, int8_t* out);

// Standalone ReLU on an int8 tensor in place: clamp at the tensor's zero point.
void relu(int8_t* data, int32_t count, int32_t zero_point);

// Dispatches on layer.op.
Status run_layer(const spec::Layer& layer, const QuantizedLayer& q, const int8_t* in, int8_t* out);

#if !defined(__ARM_FEATURE_DSP)
// Host builds: the instruction set of the layer loops. On x86-64 they are built for the
// baseline (SSE2), for AVX2 and, for the layers whose inputs lie at or above their zero point,
// for AVX-512 VNNI; each call takes the most the CPU has. All give the same bits. Capping the
// choice (Baseline, or Avx2: no VNNI) lets a test check each build on any machine that can run
// it; Auto (or Vnni) restores the choice.
enum class HostKernels : uint8_t { Auto, Baseline, Avx2, Vnni };
void set_host_kernels(HostKernels kernels);
HostKernels host_kernels();  // the most the layer loops use now: Baseline, Avx2 or Vnni
bool host_cpu_has_vnni();    // AVX-512 F, BW, VL and VNNI, and AVX2
#endif

}  // namespace cfn::nn
