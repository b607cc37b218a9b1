// The host integer reference on hand-worked values: the rounding of each requantization step,
// a dense layer and a padded convolution computed by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tools/export/float_forward.hpp"
#include "tools/export/int8_reference.hpp"
#include "tools/export/random_model.hpp"

namespace {

using namespace cfn::exporter;
constexpr int32_t kHalf = 1 << 30;  // Q31 0.5

TEST(ReferenceHighMul, RoundsTiesTowardPlusInfinityAndSaturates) {
  EXPECT_EQ(reference_high_mul(1, kHalf), 1);    // 0.5 -> 1
  EXPECT_EQ(reference_high_mul(-1, kHalf), 0);   // -0.5 -> 0
  EXPECT_EQ(reference_high_mul(-3, kHalf), -1);  // -1.5 -> -1
  EXPECT_EQ(reference_high_mul(7, kHalf), 4);    // 3.5 -> 4
  EXPECT_EQ(reference_high_mul(std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::min()),
            std::numeric_limits<int32_t>::max());
}

TEST(ReferenceDivideByPot, RoundsTiesAwayFromZero) {
  EXPECT_EQ(reference_divide_by_pot(5, 1), 3);
  EXPECT_EQ(reference_divide_by_pot(-5, 1), -3);
  EXPECT_EQ(reference_divide_by_pot(4, 1), 2);
  EXPECT_EQ(reference_divide_by_pot(-7, 2), -2);  // -1.75
  EXPECT_EQ(reference_divide_by_pot(-6, 2), -2);  // -1.5 -> -2
  EXPECT_EQ(reference_divide_by_pot(std::numeric_limits<int32_t>::min(), 31), -1);
  EXPECT_EQ(reference_divide_by_pot(9, 0), 9);
}

TEST(ReferenceRequantize, StaysWithinOneOfTheExactProduct) {
  SeededRandom rng(11);
  for (int i = 0; i < 20000; ++i) {
    const int32_t acc = static_cast<int32_t>(rng.next()) >> rng.integer(0, 24);
    const int32_t m = static_cast<int32_t>(kHalf + static_cast<int32_t>(rng.next() % kHalf));
    const int32_t shift = rng.integer(-31, 0);
    const long double exact = static_cast<long double>(acc) * m * std::ldexp(1.0L, shift - 31);
    ASSERT_LE(std::fabs(static_cast<long double>(reference_requantize(acc, m, shift)) - exact), 1.0L)
        << acc << " " << m << " " << shift;
  }
}

TEST(ReferenceRequantize, LeftShiftSaturates) {
  EXPECT_EQ(reference_requantize(2000000000, kHalf, 2), 1073741824);
  EXPECT_EQ(reference_requantize(-2000000000, kHalf, 2), -1073741824);
  EXPECT_EQ(reference_requantize(100, kHalf, 1), 100);
}

QuantizedLayerData dense_layer(bool relu) {
  QuantizedLayerData d;
  d.shape = cfn::spec::dense(3, 2, relu);
  d.weights = {2, -1, 0, -3, 1, 1};
  d.bias = {10, -5};
  d.multiplier = {kHalf, kHalf};
  d.shift = {0, -1};  // x 0.5 and x 0.25
  d.input.zero_point = 4;
  d.output.zero_point = -3;
  return d;
}

TEST(ReferenceLayer, DenseHandWorked) {
  const std::vector<int8_t> in = {14, 0, -6};  // minus zero point: 10, -4, -10
  // ch0: 2*10 + -1*-4 + 0 + 10 = 34 -> *0.5 = 17 -> +(-3) = 14
  // ch1: -3*10 + 1*-4 + 1*-10 - 5 = -49 -> *0.25 = -12.25 -> -12 -> -15
  const auto out = reference_layer(dense_layer(false), in);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], 14);
  EXPECT_EQ(out[1], -15);
  EXPECT_EQ(reference_layer(dense_layer(true), in)[1], -3);  // ReLU: clamped at the zero point
}

TEST(ReferenceLayer, ConvPadsWithInputZeroPoint) {
  QuantizedLayerData d;
  d.shape = cfn::spec::Layer{cfn::spec::Op::Conv2d, 2, 1, 1, 1, 3, 1, 1, false, false};
  d.weights = std::vector<int8_t>(9, 1);
  d.bias = {0};
  d.multiplier = {kHalf};
  d.shift = {1};  // x 1.0
  d.input.zero_point = -10;
  d.output.zero_point = 0;
  // 2x1 input, real values 3 and 5: every output sees both pixels; padding is real 0.
  const auto out = reference_layer(d, {-7, -5});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], 8);
  EXPECT_EQ(out[1], 8);
}

TEST(ReferenceLayer, WrongInputSizeIsAnError) {
  EXPECT_THROW(reference_layer(dense_layer(false), {1, 2}), ModelError);
}

}  // namespace
