// fx::Q16: construction, saturation at both limits, rounding (ties away from zero), division.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "firmware/core/math/fixed.hpp"

using cfn::fx::Q16;

namespace {
constexpr std::int32_t kMaxRaw = std::numeric_limits<std::int32_t>::max();
constexpr std::int32_t kMinRaw = std::numeric_limits<std::int32_t>::min();
constexpr double kLsb = 1.0 / 65536.0;
double to_double(Q16 v) { return static_cast<double>(v.raw()) * kLsb; }
}  // namespace

TEST(Q16, FromIntAndRatioAreExact) {
  EXPECT_EQ(Q16::from_int(3).raw(), 3 * 65536);
  EXPECT_EQ(Q16::from_int(-7).raw(), -7 * 65536);
  EXPECT_EQ(Q16::from_ratio(1, 4).raw(), 16384);
  EXPECT_EQ(Q16::from_milli(-2500).raw(), -163840);
  EXPECT_EQ(Q16::one().raw(), 65536);
}

TEST(Q16, FromIntSaturatesOutOfRange) {
  EXPECT_EQ(Q16::from_int(40000).raw(), kMaxRaw);
  EXPECT_EQ(Q16::from_int(-40000).raw(), kMinRaw);
  EXPECT_EQ(Q16::from_int(-32768).raw(), kMinRaw);  // exactly the lowest value
}

TEST(Q16, RatioRoundsToNearestTiesAwayFromZero) {
  // 1/131072 = half an LSB: ties go away from zero in both directions.
  EXPECT_EQ(Q16::from_ratio(1, 131072).raw(), 1);
  EXPECT_EQ(Q16::from_ratio(-1, 131072).raw(), -1);
  EXPECT_EQ(Q16::from_ratio(1, -131072).raw(), -1);
  // 3/262144 = 0.75 LSB -> 1; -1/262144 = -0.25 LSB -> 0.
  EXPECT_EQ(Q16::from_ratio(3, 262144).raw(), 1);
  EXPECT_EQ(Q16::from_ratio(-1, 262144).raw(), 0);
  // 1/3 = 21845.33 LSB -> 21845; -2/3 = -43690.67 LSB -> -43691.
  EXPECT_EQ(Q16::from_ratio(1, 3).raw(), 21845);
  EXPECT_EQ(Q16::from_ratio(-2, 3).raw(), -43691);
}

TEST(Q16, AddSubSaturateAtBothLimits) {
  const Q16 big = Q16::from_int(30000);
  EXPECT_EQ((big + big).raw(), kMaxRaw);
  EXPECT_EQ((-big - big).raw(), kMinRaw);
  EXPECT_EQ((Q16::max() + Q16::epsilon()).raw(), kMaxRaw);
  EXPECT_EQ((Q16::lowest() - Q16::epsilon()).raw(), kMinRaw);
  EXPECT_EQ((-Q16::lowest()).raw(), kMaxRaw);  // the one negation that would overflow
  EXPECT_EQ((Q16::from_int(5) - Q16::from_int(7)).raw(), -2 * 65536);
}

TEST(Q16, MultiplySaturatesOverflowProneProducts) {
  // 300 * 300 = 90000 > 32768; both signs.
  const Q16 a = Q16::from_int(300);
  EXPECT_EQ((a * a).raw(), kMaxRaw);
  EXPECT_EQ((a * -a).raw(), kMinRaw);
  EXPECT_EQ((Q16::lowest() * Q16::lowest()).raw(), kMaxRaw);
  // A product that overflows int32 in raw form but not in value: 181 * 181 = 32761.
  EXPECT_EQ((Q16::from_int(181) * Q16::from_int(181)).raw(), 32761 * 65536);
  // 30 m/s * 4 g (39.24 m/s^2) = 1177.2, well inside the range.
  const Q16 four_g = Q16::from_milli(39240);
  EXPECT_NEAR(to_double(Q16::from_int(30) * four_g), 30.0 * to_double(four_g), 0.5 * kLsb);
}

TEST(Q16, MultiplyRoundsNegativeProductsAwayFromZero) {
  const Q16 half_lsb_factor = Q16::from_ratio(1, 2);  // raw 32768
  // 3 LSB * 0.5 = 1.5 LSB -> 2; -3 LSB * 0.5 = -1.5 LSB -> -2 (not -1 as a shift would give).
  EXPECT_EQ((Q16::from_raw(3) * half_lsb_factor).raw(), 2);
  EXPECT_EQ((Q16::from_raw(-3) * half_lsb_factor).raw(), -2);
  EXPECT_EQ((Q16::from_raw(-1) * half_lsb_factor).raw(), -1);
  // -1 LSB * 0.25 = -0.25 LSB -> 0.
  EXPECT_EQ((Q16::from_raw(-1) * Q16::from_ratio(1, 4)).raw(), 0);
  EXPECT_EQ((Q16::from_milli(-1500) * Q16::from_int(2)).raw(), -3 * 65536);
}

TEST(Q16, DivideRoundsAndSaturates) {
  EXPECT_EQ((Q16::one() / Q16::from_int(3)).raw(), 21845);
  EXPECT_EQ((-Q16::from_int(2) / Q16::from_int(3)).raw(), -43691);
  EXPECT_EQ((Q16::from_int(20000) / Q16::from_ratio(1, 2)).raw(), kMaxRaw);
  EXPECT_EQ((Q16::from_int(-20000) / Q16::from_ratio(1, 2)).raw(), kMinRaw);
  EXPECT_EQ((Q16::from_int(6) / Q16::from_int(-4)).raw(), -98304);  // -1.5
}

TEST(Q16, DivisionByZeroSaturatesBySign) {
  EXPECT_EQ((Q16::one() / Q16::zero()).raw(), kMaxRaw);
  EXPECT_EQ((-Q16::one() / Q16::zero()).raw(), kMinRaw);
  EXPECT_EQ((Q16::zero() / Q16::zero()).raw(), 0);
  EXPECT_EQ(Q16::from_ratio(5, 0).raw(), kMaxRaw);
  EXPECT_EQ(Q16::from_ratio(-5, 0).raw(), kMinRaw);
}

TEST(Q16, ToIntRoundsTiesAwayFromZero) {
  EXPECT_EQ(Q16::from_milli(2500).to_int_round(), 3);
  EXPECT_EQ(Q16::from_milli(-2500).to_int_round(), -3);
  EXPECT_EQ(Q16::from_milli(-2499).to_int_round(), -2);
  EXPECT_EQ(Q16::from_milli(-1234).to_milli(), -1234);
}

TEST(Q16, ClampMinMaxAbs) {
  EXPECT_EQ(cfn::fx::clamp(Q16::from_int(3), -Q16::one(), Q16::one()), Q16::one());
  EXPECT_EQ(cfn::fx::clamp(Q16::from_int(-3), -Q16::one(), Q16::one()), -Q16::one());
  EXPECT_EQ(cfn::fx::abs(Q16::from_int(-3)), Q16::from_int(3));
  EXPECT_EQ(cfn::fx::min(Q16::one(), Q16::zero()), Q16::zero());
  EXPECT_EQ(cfn::fx::max(Q16::one(), Q16::zero()), Q16::one());
}

TEST(Q16, OperationsAreConstexpr) {
  constexpr Q16 v = Q16::from_ratio(3, 2) * Q16::from_int(2) + Q16::one();
  static_assert(v.raw() == 4 * 65536, "constexpr arithmetic");
  EXPECT_EQ(v.raw(), 4 * 65536);
}
