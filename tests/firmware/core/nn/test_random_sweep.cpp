// Random bit-exact sweeps that run on the host and under QEMU on the Cortex-M7 (so the SMLAD
// inner loops are swept, not only the golden vectors): the requantization on random operands
// and random conv / dense layers of odd shapes, strides, padding and saturating values, each
// against a scalar reference. The reference transcribes tools/export/int8_reference.cpp (int64
// sums over the zero-point-padded image, floor division, the double rounding); that host
// reference is itself checked against the kernels by export_bit_exact_test at a larger size.
// CI-budget sizes: a few seconds under QEMU.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "firmware/core/nn/kernels.hpp"

namespace {

using cfn::nn::QuantizedLayer;
using cfn::nn::Status;
using cfn::spec::Layer;
using cfn::spec::Op;

constexpr int64_t kI32Min = std::numeric_limits<int32_t>::min();
constexpr int64_t kI32Max = std::numeric_limits<int32_t>::max();

struct Rng {  // xorshift64*
  uint64_t s;
  uint64_t next() {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    return s * 2685821657736338717ULL;
  }
  int32_t integer(int32_t lo, int32_t hi) {  // inclusive
    return lo + static_cast<int32_t>(next() % static_cast<uint64_t>(int64_t{hi} - lo + 1));
  }
};

int64_t floor_div_pow2(int64_t v, int e) {
  const int64_t d = int64_t{1} << e;
  int64_t q = v / d;
  if (v % d != 0 && v < 0) --q;
  return q;
}
int32_t ref_high_mul(int32_t a, int32_t b) {
  if (a == kI32Min && b == kI32Min) return static_cast<int32_t>(kI32Max);
  return static_cast<int32_t>(floor_div_pow2(int64_t{a} * b + (int64_t{1} << 30), 31));
}
int32_t ref_divide_by_pot(int32_t x, int e) {
  if (e == 0) return x;
  const int64_t m = x < 0 ? -int64_t{x} : int64_t{x};
  const int64_t r = (m + (int64_t{1} << (e - 1))) / (int64_t{1} << e);
  return static_cast<int32_t>(x < 0 ? -r : r);
}
int32_t ref_requantize(int32_t acc, int32_t multiplier, int32_t shift) {
  int64_t v = acc;
  if (shift > 0) {
    v *= int64_t{1} << shift;
    v = v < kI32Min ? kI32Min : (v > kI32Max ? kI32Max : v);
  }
  const int32_t high = ref_high_mul(static_cast<int32_t>(v), multiplier);
  return shift < 0 ? ref_divide_by_pot(high, -shift) : high;
}

TEST(NnRandomSweep, RequantizeEqualsReferenceOnRandomOperands) {
  Rng rng{0x9E3779B97F4A7C15ULL};
  int32_t mismatches = 0;
  for (int i = 0; i < 100000; ++i) {
    const int32_t acc = static_cast<int32_t>(static_cast<uint32_t>(rng.next())) >> rng.integer(0, 31);
    const int32_t m = static_cast<int32_t>(static_cast<uint32_t>(rng.next()));
    const int32_t shift = rng.integer(cfn::nn::kMinShift, cfn::nn::kMaxShift);
    if (cfn::nn::requantize(acc, m, shift) != ref_requantize(acc, m, shift)) {
      if (mismatches++ < 3) {
        EXPECT_EQ(cfn::nn::requantize(acc, m, shift), ref_requantize(acc, m, shift)) << acc << " " << m << " " << shift;
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
}

constexpr int kMaxIn = 2048, kMaxWeights = 20000, kMaxOut = 1024, kMaxOutC = 80;
int8_t g_in[kMaxIn], g_w[kMaxWeights], g_out[kMaxOut], g_ref[kMaxOut];
int32_t g_bias[kMaxOutC], g_mult[kMaxOutC], g_shift[kMaxOutC];

void reference_layer(const Layer& s, const QuantizedLayer& q, const int8_t* in, int8_t* out) {
  const int64_t zp = q.input_zero_point;
  int n = 0;
  for (int oy = 0; oy < s.out_h(); ++oy)
    for (int ox = 0; ox < s.out_w(); ++ox)
      for (int oc = 0; oc < s.out_c; ++oc) {
        int64_t sum = 0;
        for (int ky = 0; ky < s.kernel; ++ky)
          for (int kx = 0; kx < s.kernel; ++kx)
            for (int ic = 0; ic < s.in_c; ++ic) {
              const int y = oy * s.stride - s.pad + ky, x = ox * s.stride - s.pad + kx;
              const int64_t v = (y < 0 || y >= s.in_h || x < 0 || x >= s.in_w) ? zp : in[(y * s.in_w + x) * s.in_c + ic];
              sum += (v - zp) * q.weights[((oc * s.kernel + ky) * s.kernel + kx) * s.in_c + ic];
            }
        sum += q.bias[oc];
        sum = sum < kI32Min ? kI32Min : (sum > kI32Max ? kI32Max : sum);
        int64_t r = ref_requantize(static_cast<int32_t>(sum), q.multiplier[oc], q.shift[oc]);
        r += q.output_zero_point;
        const int64_t lo = s.relu ? q.output_zero_point : -128;
        r = r < lo ? lo : (r > 127 ? 127 : r);
        out[n++] = static_cast<int8_t>(r);
      }
}

// One random layer (extreme: inputs at -128/127, weights at +-127, biases near the int32
// limits, left shifts), run through the kernels and the reference; returns the mismatches.
// from_zero_point: every input at or above the input zero point, as a ReLU leaves them (the
// inputs the host's VNNI loops take; extreme: inputs at the zero point or 127).
int sweep_one(Rng& rng, const Layer& s, bool extreme, bool from_zero_point = false) {
  QuantizedLayer q{g_w, g_bias, g_mult, g_shift, 0, 0};
  q.input_zero_point = extreme ? (rng.integer(0, 1) ? 127 : -128) : rng.integer(-128, 127);
  q.output_zero_point = rng.integer(-128, 127);
  const int32_t low = from_zero_point ? q.input_zero_point : -128;
  for (int i = 0; i < s.in_size(); ++i) g_in[i] = static_cast<int8_t>(extreme ? (rng.integer(0, 1) ? 127 : low) : rng.integer(low, 127));
  for (int i = 0; i < s.weight_count(); ++i) g_w[i] = static_cast<int8_t>(extreme ? (rng.integer(0, 1) ? 127 : -127) : rng.integer(-127, 127));
  const int32_t fan_in = s.kernel * s.kernel * s.in_c;
  for (int c = 0; c < s.out_c; ++c) {
    g_bias[c] = rng.integer(-300 * fan_in, 300 * fan_in);
    if (extreme && rng.integer(0, 3) == 0) g_bias[c] = rng.integer(0, 1) ? static_cast<int32_t>(kI32Max) - rng.integer(0, 1000)
                                                                          : static_cast<int32_t>(kI32Min) + rng.integer(0, 1000);
    g_mult[c] = static_cast<int32_t>((1U << 30) + static_cast<uint32_t>(rng.next() % (1U << 30)));
    int32_t log2_fan_in = 0;
    while ((1 << log2_fan_in) < fan_in) ++log2_fan_in;
    g_shift[c] = -(log2_fan_in + rng.integer(4, 8));
    if (extreme && rng.integer(0, 4) == 0) g_shift[c] = rng.integer(1, 8);
  }
  for (int i = 0; i < s.out_size(); ++i) g_out[i] = 0;
  if (cfn::nn::run_layer(s, q, g_in, g_out) != Status::Ok) return 1000;
  reference_layer(s, q, g_in, g_ref);
  int bad = 0;
  for (int i = 0; i < s.out_size(); ++i) bad += g_out[i] != g_ref[i] ? 1 : 0;
  return bad;
}

void conv_sweep(bool from_zero_point = false) {
  Rng rng{from_zero_point ? 54321ULL : 12345ULL};
  int layers = 0, mismatches = 0;
  while (layers < 300) {
    const int32_t k = rng.integer(1, 5);
    const Layer s{Op::Conv2d, rng.integer(1, 9), rng.integer(1, 9), rng.integer(1, 13), rng.integer(1, 12),
                  k, rng.integer(1, 3), rng.integer(0, k - 1), rng.integer(0, 1) == 1, false};
    if (s.out_h() <= 0 || s.out_w() <= 0 || s.out_size() > kMaxOut || s.in_size() > kMaxIn || s.weight_count() > kMaxWeights) continue;
    const int bad = sweep_one(rng, s, layers % 4 == 3, from_zero_point);
    if (bad != 0 && mismatches == 0) {
      EXPECT_EQ(bad, 0) << "conv in " << s.in_h << "x" << s.in_w << "x" << s.in_c << " out_c " << s.out_c << " k " << k
                        << " stride " << s.stride << " pad " << s.pad;
    }
    mismatches += bad;
    ++layers;
  }
  EXPECT_EQ(mismatches, 0);
}

// Shapes the random sweep does not reach, one per branch of the host kernels: more channels
// than one output-stage chunk (64), and more weights than the host widens on its stack (16384
// int16), which takes the int8 path.
void wide_and_large_convs(bool from_zero_point = false) {
  Rng rng{from_zero_point ? 2424ULL : 4242ULL};
  const Layer wide{Op::Conv2d, 5, 5, 3, 70, 3, 2, 1, true, false};
  const Layer large{Op::Conv2d, 4, 4, 40, 17, 5, 2, 2, true, false};
  ASSERT_GT(int64_t{large.out_c} * 1008, 16384);  // filter 1000 taps, padded to 1008
  for (int round = 0; round < 4; ++round) {
    EXPECT_EQ(sweep_one(rng, wide, round % 2 == 1, from_zero_point), 0) << "wide conv, round " << round;
    EXPECT_EQ(sweep_one(rng, large, round % 2 == 1, from_zero_point), 0) << "large conv, round " << round;
  }
}

void wide_dense(bool from_zero_point = false) {
  Rng rng{from_zero_point ? 999ULL : 99ULL};
  const Layer s{Op::Dense, 1, 1, 150, 75, 1, 1, 0, true, false};
  for (int round = 0; round < 4; ++round) {
    EXPECT_EQ(sweep_one(rng, s, round % 2 == 1, from_zero_point), 0) << "round " << round;
  }
}

void dense_sweep(bool from_zero_point = false) {
  Rng rng{from_zero_point ? 7777ULL : 777ULL};
  int mismatches = 0;
  for (int layers = 0; layers < 300; ++layers) {
    const Layer s{Op::Dense, 1, 1, rng.integer(1, 300), rng.integer(1, 12), 1, 1, 0, rng.integer(0, 1) == 1, false};
    const int bad = sweep_one(rng, s, layers % 4 == 3, from_zero_point);
    if (bad != 0 && mismatches == 0) {
      EXPECT_EQ(bad, 0) << "dense " << s.in_c << " -> " << s.out_c;
    }
    mismatches += bad;
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(NnRandomSweep, RandomConvShapesStridesAndPaddingMatchReference) { conv_sweep(); }
TEST(NnRandomSweep, WideAndLargeConvLayersMatchReference) { wide_and_large_convs(); }
TEST(NnRandomSweep, DenseLayerWiderThanOneOutputChunkMatchesReference) { wide_dense(); }
TEST(NnRandomSweep, RandomDenseSizesAndSaturatingValuesMatchReference) { dense_sweep(); }

// The same sweeps with every input at or above its zero point (the inputs of a layer after a
// ReLU): on a host with AVX-512 VNNI these take the VNNI loops.
void sweeps_from_zero_point() {
  conv_sweep(true);
  wide_and_large_convs(true);
  wide_dense(true);
  dense_sweep(true);
}
TEST(NnRandomSweep, LayersWhoseInputsLieAtOrAboveTheirZeroPointMatchReference) { sweeps_from_zero_point(); }

#if !defined(__ARM_FEATURE_DSP)
void every_sweep() {
  conv_sweep();
  wide_and_large_convs();
  wide_dense();
  dense_sweep();
  sweeps_from_zero_point();
}

// The host kernels' baseline build (SSE2 on x86-64) forced: a CPU without AVX2 runs it, so it
// is checked on every machine, not only where it would be picked.
TEST(NnRandomSweep, BaselineHostKernelsMatchReference) {
  cfn::nn::set_host_kernels(cfn::nn::HostKernels::Baseline);
  EXPECT_EQ(cfn::nn::host_kernels(), cfn::nn::HostKernels::Baseline);
  every_sweep();
  cfn::nn::set_host_kernels(cfn::nn::HostKernels::Auto);
}

// AVX2 without VNNI forced, on a host that has AVX2: the loops an AVX2 CPU without AVX-512 runs.
TEST(NnRandomSweep, Avx2HostKernelsMatchReference) {
  cfn::nn::set_host_kernels(cfn::nn::HostKernels::Avx2);
  if (cfn::nn::host_kernels() != cfn::nn::HostKernels::Avx2) {
    cfn::nn::set_host_kernels(cfn::nn::HostKernels::Auto);
    GTEST_SKIP() << "this CPU has no AVX2";
  }
  every_sweep();
  cfn::nn::set_host_kernels(cfn::nn::HostKernels::Auto);
}

// The VNNI loops are the choice wherever the CPU has them; where it does not, the sweeps above
// ran the AVX2 or baseline loops instead, and this says so.
TEST(NnRandomSweep, VnniHostKernelsAreChosenWhereTheCpuHasThem) {
  cfn::nn::set_host_kernels(cfn::nn::HostKernels::Auto);
  if (!cfn::nn::host_cpu_has_vnni()) GTEST_SKIP() << "this CPU has no AVX-512 VNNI (F, BW, VL, VNNI)";
  EXPECT_EQ(cfn::nn::host_kernels(), cfn::nn::HostKernels::Vnni);
}
#endif

}  // namespace
