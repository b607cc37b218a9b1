// Hand-worked behaviour of the int8 kernels and the network runner: the rounding of
// requantize, ReLU at the output zero point, padding with the input zero point, the arena
// sizes from the spec, the checks that reject a bad network before any work, FNV-1a.
#include <gtest/gtest.h>

#include "firmware/core/nn/kernels.hpp"
#include "firmware/core/nn/network.hpp"

namespace {

using cfn::nn::QuantizedLayer;
using cfn::nn::Status;
using cfn::spec::Layer;
using cfn::spec::Op;

constexpr int32_t kOne = 1 << 30;  // Q31 mantissa 0.5; with shift 1 the multiplier is 1.0

int st(Status s) { return static_cast<int>(s); }

TEST(NnRequantizeRounding, UnitMultiplierKeepsValueAndHalvesRoundAwayFromZero) {
  EXPECT_EQ(cfn::nn::requantize(100, kOne, 1), 100);    // x 1.0
  EXPECT_EQ(cfn::nn::requantize(-100, kOne, 1), -100);
  EXPECT_EQ(cfn::nn::requantize(100, kOne, -2), 13);   // 100 * 0.5 / 4 = 12.5 -> 13
  EXPECT_EQ(cfn::nn::requantize(-100, kOne, -2), -13);  // -12.5 -> -13 (away from zero)
  EXPECT_EQ(cfn::nn::requantize(1, kOne, 0), 1);       // high-mul tie 0.5 rounds up
  EXPECT_EQ(cfn::nn::requantize(-1, kOne, 0), 0);      // -0.5 rounds up as well
}

TEST(NnRequantizeRounding, LeftShiftSaturatesInsteadOfOverflowing) {
  EXPECT_EQ(cfn::nn::requantize(2000000000, kOne, 2), 1073741824);  // (2^31 - 1) * 0.5, rounded
  EXPECT_EQ(cfn::nn::requantize(-2000000000, kOne, 2), -1073741824);
}

// dense 2 -> 2: channel 0 = +x0, channel 1 = -x0, multiplier 1.0, output zero point -10.
constexpr int8_t kDenseWeights[4] = {1, 0, -1, 0};
constexpr int32_t kZeroBias[2] = {0, 0};
constexpr int32_t kUnitMultiplier[2] = {kOne, kOne};
constexpr int32_t kUnitShift[2] = {1, 1};
constexpr QuantizedLayer kSignLayer{kDenseWeights, kZeroBias, kUnitMultiplier, kUnitShift, 0, -10};

TEST(NnDenseRelu, ReluClampsAtOutputZeroPoint) {
  const Layer relu_layer{Op::Dense, 1, 1, 2, 2, 1, 1, 0, true, false};
  const int8_t in[2] = {50, 0};
  int8_t out[2] = {0, 0};
  EXPECT_EQ(st(cfn::nn::dense(relu_layer, kSignLayer, in, out)), st(Status::Ok));
  EXPECT_EQ(out[0], 40);   // 50 + (-10)
  EXPECT_EQ(out[1], -10);  // -50 - 10 = -60, clamped at the zero point (real 0)
}

TEST(NnDenseRelu, WithoutReluNegativeValuesPass) {
  const Layer linear{Op::Dense, 1, 1, 2, 2, 1, 1, 0, false, false};
  const int8_t in[2] = {50, 0};
  int8_t out[2] = {0, 0};
  EXPECT_EQ(st(cfn::nn::dense(linear, kSignLayer, in, out)), st(Status::Ok));
  EXPECT_EQ(out[1], -60);
}

TEST(NnConvPadding, PaddedTapsAreTheInputZeroPoint) {
  // 1x1 input holding the zero point 5: every tap (8 padded, 1 real) is real 0, so the
  // output is the bias alone. Zero padding with 0 instead would give 9 - 1 taps of -5.
  const Layer l{Op::Conv2d, 1, 1, 1, 1, 3, 2, 1, false, false};
  const int8_t w[9] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
  const int32_t bias[1] = {7};
  const int32_t m[1] = {kOne};
  const int32_t sh[1] = {1};
  const QuantizedLayer q{w, bias, m, sh, 5, 0};
  const int8_t in[1] = {5};
  int8_t out[1] = {0};
  EXPECT_EQ(st(cfn::nn::conv2d(l, q, in, out)), st(Status::Ok));
  EXPECT_EQ(out[0], 7);
}

TEST(NnRelu, StandaloneReluClampsBelowZeroPoint) {
  int8_t v[4] = {-128, -20, -19, 100};
  cfn::nn::relu(v, 4, -20);
  EXPECT_EQ(v[0], -20);
  EXPECT_EQ(v[1], -20);
  EXPECT_EQ(v[2], -19);
  EXPECT_EQ(v[3], 100);
}

TEST(NnCheckLayer, RejectsNullShapeAndQuantizationErrors) {
  const Layer good{Op::Dense, 1, 1, 2, 2, 1, 1, 0, true, false};
  EXPECT_EQ(st(cfn::nn::check_layer(good, kSignLayer)), st(Status::Ok));
  QuantizedLayer no_weights = kSignLayer;
  no_weights.weights = nullptr;
  EXPECT_EQ(st(cfn::nn::check_layer(good, no_weights)), st(Status::NullPointer));
  const Layer dense_2d{Op::Dense, 2, 1, 1, 2, 1, 1, 0, true, false};
  EXPECT_EQ(st(cfn::nn::check_layer(dense_2d, kSignLayer)), st(Status::BadShape));
  const Layer pad_too_big{Op::Conv2d, 4, 4, 1, 2, 3, 1, 3, true, false};
  EXPECT_EQ(st(cfn::nn::check_layer(pad_too_big, kSignLayer)), st(Status::BadShape));
  const Layer kernel_too_big{Op::Conv2d, 1, 1, 1, 2, 5, 2, 0, true, false};
  EXPECT_EQ(st(cfn::nn::check_layer(kernel_too_big, kSignLayer)), st(Status::BadShape));
  const int32_t bad_shift[2] = {1, 31};
  QuantizedLayer shifted = kSignLayer;
  shifted.shift = bad_shift;
  EXPECT_EQ(st(cfn::nn::check_layer(good, shifted)), st(Status::BadQuantization));
  QuantizedLayer bad_zp = kSignLayer;
  bad_zp.output_zero_point = 128;
  EXPECT_EQ(st(cfn::nn::check_layer(good, bad_zp)), st(Status::BadQuantization));
}

TEST(NnCheckLayer, RejectsShapesWhoseAccumulatorCouldOverflow) {
  // Bound: taps * max|x - zp| * 128 <= INT32_MAX; with zp = -128, max|x - zp| = 255, so at
  // most 65793 taps. 5 x 5 x 2631 = 65775 taps fit, 5 x 5 x 2632 = 65800 do not.
  QuantizedLayer q = kSignLayer;
  q.input_zero_point = -128;
  const Layer fits{Op::Conv2d, 5, 5, 2631, 2, 5, 1, 0, true, false};
  const Layer too_wide{Op::Conv2d, 5, 5, 2632, 2, 5, 1, 0, true, false};
  EXPECT_EQ(st(cfn::nn::check_layer(fits, q)), st(Status::Ok));
  EXPECT_EQ(st(cfn::nn::check_layer(too_wide, q)), st(Status::BadShape));
  // A zero point of 0 halves the input range (max |x| = 128): twice the taps fit.
  q.input_zero_point = 0;
  EXPECT_EQ(st(cfn::nn::check_layer(too_wide, q)), st(Status::Ok));
  const Layer huge{Op::Conv2d, 64, 64, 4096, 2, 64, 1, 0, true, false};
  EXPECT_EQ(st(cfn::nn::check_layer(huge, q)), st(Status::BadShape));
}

constexpr std::array<Layer, 2> kTwoLayers{Layer{Op::Dense, 1, 1, 2, 2, 1, 1, 0, true, false},
                                          Layer{Op::Dense, 1, 1, 2, 2, 1, 1, 0, false, false}};

TEST(NnRunNetwork, RunsLayersInOrderThroughArena) {
  const QuantizedLayer second{kDenseWeights, kZeroBias, kUnitMultiplier, kUnitShift, -10, 0};
  const QuantizedLayer layers[2] = {kSignLayer, second};
  cfn::nn::ActivationArena<2> arena{};
  const int8_t in[2] = {50, 0};
  int8_t out[2] = {0, 0};
  EXPECT_EQ(st(cfn::nn::run_network(kTwoLayers, layers, in, out, arena)), st(Status::Ok));
  // layer 0 -> {40, -10} (real 50, 0); layer 1 reads real 50 -> {50, -50}.
  EXPECT_EQ(arena.first[0], 40);
  EXPECT_EQ(out[0], 50);
  EXPECT_EQ(out[1], -50);
}

TEST(NnRunNetwork, RejectsMismatchedZeroPointsTinyArenaAndAliasedInput) {
  const QuantizedLayer layers[2] = {kSignLayer, kSignLayer};  // layer 1 reads zp 0, layer 0 wrote -10
  cfn::nn::ActivationArena<2> arena{};
  const int8_t in[2] = {50, 0};
  int8_t out[2] = {9, 9};
  EXPECT_EQ(st(cfn::nn::run_network(kTwoLayers, layers, in, out, arena)), st(Status::BadQuantization));
  EXPECT_EQ(out[0], 9);  // nothing computed on a bad network

  const QuantizedLayer second{kDenseWeights, kZeroBias, kUnitMultiplier, kUnitShift, -10, 0};
  const QuantizedLayer ok_layers[2] = {kSignLayer, second};
  cfn::nn::ActivationArena<1> small{};
  EXPECT_EQ(st(cfn::nn::run_network(kTwoLayers, ok_layers, in, out, small)), st(Status::ArenaTooSmall));
  EXPECT_EQ(st(cfn::nn::run_network(kTwoLayers, ok_layers, arena.first.data(), out, arena)), st(Status::ShapeMismatch));

  const std::array<Layer, 2> unchained{Layer{Op::Dense, 1, 1, 2, 2, 1, 1, 0, true, false},
                                       Layer{Op::Dense, 1, 1, 3, 2, 1, 1, 0, false, false}};
  EXPECT_EQ(st(cfn::nn::run_network(unchained, ok_layers, in, out, arena)), st(Status::ShapeMismatch));
}

TEST(NnArena, SizesComeFromTheLargestActivationOfTheSpec) {
  EXPECT_EQ(static_cast<int64_t>(cfn::nn::kPerceptionBufferBytes), int64_t{24 * 32 * 20});  // conv1 output
  EXPECT_EQ(static_cast<int64_t>(cfn::nn::kCfnBufferBytes), int64_t{64});
  EXPECT_EQ(static_cast<int64_t>(sizeof(cfn::nn::ActivationArena<cfn::nn::kPerceptionBufferBytes>)), int64_t{2 * 15360});
}

TEST(NnHash, Fnv1a64MatchesPublishedValues) {
  EXPECT_TRUE(cfn::nn::fnv1a64_int8(cfn::nn::kFnvOffset, nullptr, 0) == 0xCBF29CE484222325ULL);
  const int8_t a[1] = {'a'};
  EXPECT_TRUE(cfn::nn::fnv1a64_int8(cfn::nn::kFnvOffset, a, 1) == 0xAF63DC4C8601EC8CULL);
  // int32 hashing is little-endian: 0x64636261 hashes as the bytes "abcd".
  const int8_t abcd[4] = {'a', 'b', 'c', 'd'};
  const int32_t word[1] = {0x64636261};
  EXPECT_TRUE(cfn::nn::fnv1a64_int32(cfn::nn::kFnvOffset, word, 1) == cfn::nn::fnv1a64_int8(cfn::nn::kFnvOffset, abcd, 4));
}

}  // namespace
