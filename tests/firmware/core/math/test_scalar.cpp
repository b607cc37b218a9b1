// sqrt, sin/cos, atan2: maximum error against a double reference over dense sweeps. The bounds
// checked here are the ones stated in firmware/core/math/scalar.hpp.
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <cstdint>

#include "firmware/core/math/scalar.hpp"

using cfn::fx::Q16;

namespace {
constexpr double kLsb = 1.0 / 65536.0;
constexpr double kPi = 3.14159265358979323846;
double to_double(Q16 v) { return static_cast<double>(v.raw()) * kLsb; }
double err_lsb(Q16 got, double want) { return std::fabs(to_double(got) - want) / kLsb; }
}  // namespace

TEST(Sqrt, WithinHalfLsbOverTheWholeRange) {
  double worst = 0.0;
  // 150k points: dense near 0 (raw 0..50000 step 1) plus a geometric-ish sweep to the max.
  for (std::int32_t raw = 0; raw < 50000; ++raw) {
    const Q16 x = Q16::from_raw(raw);
    const double e = err_lsb(cfn::math::sqrt(x), std::sqrt(to_double(x)));
    if (e > worst) worst = e;
  }
  for (std::int64_t raw = 50000; raw <= 2147483647; raw += 21474) {
    const Q16 x = Q16::from_raw(static_cast<std::int32_t>(raw));
    const double e = err_lsb(cfn::math::sqrt(x), std::sqrt(to_double(x)));
    if (e > worst) worst = e;
  }
  EXPECT_LE(worst, 0.5) << "worst sqrt error in LSB: " << worst;
  EXPECT_EQ(cfn::math::sqrt(Q16::from_int(4)).raw(), 2 * 65536);
  EXPECT_EQ(cfn::math::sqrt(Q16::from_int(-4)).raw(), 0);
}

TEST(SinCos, WithinSixTenthsLsbAroundTheCircle) {
  double worst_sin = 0.0;
  double worst_cos = 0.0;
  // -2pi..2pi in steps of 1 LSB * 5: ~165k points.
  for (std::int32_t raw = -411775; raw <= 411775; raw += 5) {
    const Q16 a = Q16::from_raw(raw);
    const cfn::math::SinCos sc = cfn::math::sincos(a);
    const double es = err_lsb(sc.sin, std::sin(to_double(a)));
    const double ec = err_lsb(sc.cos, std::cos(to_double(a)));
    if (es > worst_sin) worst_sin = es;
    if (ec > worst_cos) worst_cos = ec;
  }
  EXPECT_LE(worst_sin, 0.6) << "worst sin error in LSB: " << worst_sin;
  EXPECT_LE(worst_cos, 0.6) << "worst cos error in LSB: " << worst_cos;
}

TEST(SinCos, LargeAnglesReduceCorrectly) {
  double worst = 0.0;
  // The whole Q16 range, 20k points.
  for (std::int64_t raw = -2147483647; raw <= 2147483647; raw += 214748) {
    const Q16 a = Q16::from_raw(static_cast<std::int32_t>(raw));
    const double es = err_lsb(cfn::math::sin(a), std::sin(to_double(a)));
    const double ec = err_lsb(cfn::math::cos(a), std::cos(to_double(a)));
    if (es > worst) worst = es;
    if (ec > worst) worst = ec;
  }
  EXPECT_LE(worst, 0.6) << "worst sin/cos error at large angles in LSB: " << worst;
}

TEST(SinCos, QuadrantSigns) {
  EXPECT_GT(cfn::math::sin(Q16::from_ratio(1, 2)).raw(), 0);
  EXPECT_LT(cfn::math::sin(Q16::from_ratio(-1, 2)).raw(), 0);
  EXPECT_LT(cfn::math::cos(Q16::from_int(2)).raw(), 0);
  EXPECT_EQ(cfn::math::cos(Q16::zero()).raw(), 65536);
  EXPECT_EQ(cfn::math::sin(Q16::zero()).raw(), 0);
}

TEST(Atan2, WithinHalfLsbPlusMarginAllAround) {
  double worst = 0.0;
  // Points on circles of radius 0.01 .. 1000 m (6 radii x 25k angles = 150k points).
  const double radii[] = {0.01, 0.1, 1.0, 10.0, 100.0, 1000.0};
  for (const double r : radii) {
    for (int k = 0; k < 25000; ++k) {
      const double t = -kPi + 2.0 * kPi * (static_cast<double>(k) + 0.5) / 25000.0;
      const Q16 y = Q16::from_raw(static_cast<std::int32_t>(std::lround(r * std::sin(t) * 65536.0)));
      const Q16 x = Q16::from_raw(static_cast<std::int32_t>(std::lround(r * std::cos(t) * 65536.0)));
      const double e = err_lsb(cfn::math::atan2(y, x), std::atan2(to_double(y), to_double(x)));
      if (e > worst) worst = e;
    }
  }
  EXPECT_LE(worst, 0.55) << "worst atan2 error in LSB: " << worst;
}

// The answers themselves, bit for bit: every flight's attitude and heading go through atan2, so
// a faster form must give the same raw values (the hash was taken from the CORDIC loop with an
// early exit and a shifting normalisation, before the branchless form).
TEST(Atan2, GivesThePinnedAnswersBitForBit) {
  std::uint64_t hash = 1469598103934665603ULL;  // FNV-1a over the raw answers
  const auto add = [&hash](Q16 y, Q16 x) {
    const auto r = static_cast<std::uint32_t>(cfn::math::atan2(y, x).raw());
    for (int b = 0; b < 4; ++b) {
      hash ^= (r >> (8 * b)) & 0xFFU;
      hash *= 1099511628211ULL;
    }
  };
  for (int y = -200; y <= 200; ++y)  // every small pair: the early exits, the axes, the origin
    for (int x = -200; x <= 200; ++x) add(Q16::from_raw(y), Q16::from_raw(x));
  std::uint64_t lcg = 12345;
  for (int k = 0; k < 200000; ++k) {  // raw values over the whole range, and at every magnitude
    lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    const auto y = static_cast<std::int32_t>(lcg >> 32);
    const unsigned shift = 1U + static_cast<unsigned>((lcg >> 8) & 31U);  // 1..32: x fits, negated too
    const auto magnitude = static_cast<std::int32_t>(static_cast<std::uint32_t>(lcg) >> (shift > 31U ? 31U : shift));
    add(Q16::from_raw(y >> (shift / 2U)), Q16::from_raw((lcg & 1U) ? -magnitude : magnitude));
  }
  const std::int32_t edges[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, INT32_MAX};
  for (const std::int32_t a : edges)
    for (const std::int32_t b : edges) add(Q16::from_raw(a), Q16::from_raw(b));
  EXPECT_EQ(hash, 4825490486854255889ULL) << "atan2's answers changed (hash " << hash << ")";
}

TEST(Atan2, AxesAndOrigin) {
  const Q16 one = Q16::one();
  EXPECT_EQ(cfn::math::atan2(Q16::zero(), Q16::zero()).raw(), 0);
  EXPECT_EQ(cfn::math::atan2(Q16::zero(), one).raw(), 0);
  EXPECT_NEAR(to_double(cfn::math::atan2(one, Q16::zero())), kPi / 2, kLsb);
  EXPECT_NEAR(to_double(cfn::math::atan2(-one, Q16::zero())), -kPi / 2, kLsb);
  EXPECT_NEAR(to_double(cfn::math::atan2(Q16::zero(), -one)), kPi, kLsb);
  EXPECT_NEAR(to_double(cfn::math::atan2(Q16::max(), Q16::max())), kPi / 4, kLsb);
}

TEST(WrapPi, FoldsIntoHalfOpenCircle) {
  EXPECT_NEAR(to_double(cfn::math::wrap_pi(Q16::from_int(4))), 4.0 - 2 * kPi, kLsb);
  EXPECT_NEAR(to_double(cfn::math::wrap_pi(Q16::from_int(-4))), -4.0 + 2 * kPi, kLsb);
  EXPECT_NEAR(to_double(cfn::math::wrap_pi(Q16::from_int(1000))), std::remainder(1000.0, 2 * kPi), kLsb);
}
