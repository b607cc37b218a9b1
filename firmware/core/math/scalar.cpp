#include "firmware/core/math/scalar.hpp"

#include <array>
#include <cstdint>

namespace cfn::math {
namespace {

using fx::detail::round_shift;
using fx::detail::saturate_i32;

// 2*pi and pi/2 in Q32 (angle reduction keeps 16 extra bits so |x| up to 32768 rad stays exact
// to < 1e-6 rad), pi in Q30 (CORDIC angles).
constexpr std::int64_t kTwoPiQ32 = 26986075409;
constexpr std::int64_t kHalfPiQ32 = 6746518852;
constexpr std::int64_t kPiQ30 = 3373259426;
constexpr std::int64_t kOneQ30 = std::int64_t{1} << 30;

// Taylor coefficients 1/n! in Q30.
constexpr std::int64_t kInv2 = 536870912;
constexpr std::int64_t kInv6 = 178956971;
constexpr std::int64_t kInv24 = 44739243;
constexpr std::int64_t kInv120 = 8947849;
constexpr std::int64_t kInv720 = 1491308;
constexpr std::int64_t kInv5040 = 213044;
constexpr std::int64_t kInv40320 = 26631;

// atan(2^-i) in Q30, i = 0..31.
constexpr std::array<std::int64_t, 32> kAtanTableQ30 = {
    843314857, 497837829, 263043837, 133525159, 67021687, 33543516, 16775851, 8388437,
    4194283,   2097149,   1048576,   524288,    262144,   131072,   65536,    32768,
    16384,     8192,      4096,      2048,      1024,     512,      256,      128,
    64,        32,        16,        8,         4,        2,        1,        0};

constexpr std::int64_t mul_q30(std::int64_t a, std::int64_t b) { return round_shift(a * b, 30); }

constexpr fx::Q16 q30_to_q16(std::int64_t v) { return fx::Q16::from_raw(saturate_i32(round_shift(v, 14))); }

// Reduces an angle in Q32 to [-pi, pi].
constexpr std::int64_t reduce_pi_q32(std::int64_t a) {
  std::int64_t r = a % kTwoPiQ32;  // in (-2pi, 2pi), sign of a
  if (r > kTwoPiQ32 / 2) r -= kTwoPiQ32;
  if (r < -kTwoPiQ32 / 2) r += kTwoPiQ32;
  return r;
}

}  // namespace

std::uint64_t isqrt_round(std::uint64_t op) {
  std::uint64_t res = 0;
  std::uint64_t bit = std::uint64_t{1} << 62;
  while (bit > op) bit >>= 2;  // at most 32 steps
  while (bit != 0) {            // at most 32 steps
    if (op >= res + bit) {
      op -= res + bit;
      res = (res >> 1) + bit;
    } else {
      res >>= 1;
    }
    bit >>= 2;
  }
  // Round to nearest: remainder op = N - res^2; round up when N > res^2 + res (ties impossible:
  // N - res^2 = res + 0.5 has no integer solution).
  if (op > res) ++res;
  return res;
}

fx::Q16 sqrt(fx::Q16 x) {
  if (x.raw() <= 0) return fx::Q16::zero();
  // sqrt(raw / 2^16) * 2^16 = sqrt(raw * 2^16).
  const std::uint64_t res = isqrt_round(static_cast<std::uint64_t>(x.raw()) << 16);
  return fx::Q16::from_raw(saturate_i32(static_cast<std::int64_t>(res)));
}

SinCos sincos(fx::Q16 angle_rad) {
  const std::int64_t r = reduce_pi_q32(static_cast<std::int64_t>(angle_rad.raw()) * 65536);
  // Quadrant n = round(r / (pi/2)) in -2..2, remainder y in [-pi/4, pi/4].
  std::int64_t n = (r >= 0 ? r + kHalfPiQ32 / 2 : r - kHalfPiQ32 / 2) / kHalfPiQ32;
  const std::int64_t y = round_shift(r - n * kHalfPiQ32, 2);  // Q30
  const std::int64_t y2 = mul_q30(y, y);
  // Horner forms of y - y^3/3! + y^5/5! - y^7/7! and 1 - y^2/2! + y^4/4! - y^6/6! + y^8/8!.
  const std::int64_t s = y + mul_q30(y, mul_q30(y2, -kInv6 + mul_q30(y2, kInv120 - mul_q30(y2, kInv5040))));
  const std::int64_t c =
      kOneQ30 + mul_q30(y2, -kInv2 + mul_q30(y2, kInv24 + mul_q30(y2, -kInv720 + mul_q30(y2, kInv40320))));
  if (n < 0) n += 4;  // -2 (r near -pi) is quadrant 2, -1 is quadrant 3
  std::int64_t sin_v = s;
  std::int64_t cos_v = c;
  switch (n) {
    case 1: sin_v = c; cos_v = -s; break;
    case 2: sin_v = -s; cos_v = -c; break;
    case 3: sin_v = -c; cos_v = s; break;
    default: break;
  }
  return SinCos{q30_to_q16(sin_v), q30_to_q16(cos_v)};
}

fx::Q16 sin(fx::Q16 angle_rad) { return sincos(angle_rad).sin; }
fx::Q16 cos(fx::Q16 angle_rad) { return sincos(angle_rad).cos; }

fx::Q16 atan2(fx::Q16 y, fx::Q16 x) {
  std::int64_t xs = x.raw();
  std::int64_t ys = y.raw();
  if (xs == 0 && ys == 0) return fx::Q16::zero();
  // Fold into the right half-plane; the rotation by pi is added back at the end.
  std::int64_t angle = 0;
  if (xs < 0) {
    angle = ys >= 0 ? kPiQ30 : -kPiQ30;
    xs = -xs;
    ys = -ys;
  }
  // Normalise so the larger magnitude sits at bit 58 (CORDIC gain 1.65 * sqrt(2) < 2^1.3):
  // shift by the distance of its top bit from bit 58 (m >= 1, so at most 58).
  const std::int64_t ay = ys < 0 ? -ys : ys;
  const std::int64_t m = xs > ay ? xs : ay;
  const int top_bit = 63 - __builtin_clzll(static_cast<unsigned long long>(m));
  const int shift = top_bit < 58 ? 58 - top_bit : 0;
  // Multiplying, not shifting: a left shift of a negative value is undefined in C++17.
  const std::int64_t scale = std::int64_t{1} << shift;
  xs *= scale;
  ys *= scale;
  // Each rotation turns towards y = 0 by the sign of y (none once y is 0, which then stays 0).
  // Written without branches: the direction is data, and a mispredicted branch per iteration
  // cost more than the arithmetic.
  std::int64_t z = 0;
  for (int i = 0; i < 32; ++i) {
    const std::int64_t d = static_cast<std::int64_t>(ys > 0) - static_cast<std::int64_t>(ys < 0);
    const std::int64_t dx = ys >> i;
    const std::int64_t dy = xs >> i;
    xs += d * dx;
    ys -= d * dy;
    z += d * kAtanTableQ30[static_cast<std::size_t>(i)];
  }
  std::int64_t result = angle + z;
  if (result > kPiQ30) result -= 2 * kPiQ30;
  if (result < -kPiQ30) result += 2 * kPiQ30;
  return q30_to_q16(result);
}

fx::Q16 wrap_pi(fx::Q16 angle_rad) {
  const std::int64_t r = reduce_pi_q32(static_cast<std::int64_t>(angle_rad.raw()) * 65536);
  return fx::Q16::from_raw(saturate_i32(round_shift(r, 16)));
}

}  // namespace cfn::math
