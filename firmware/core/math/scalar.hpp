// Elementary functions on fx::Q16 (angles in radians).
//
// Maximum absolute errors against a double reference evaluated at the same Q16 input
// (1 LSB = 2^-16 = 1.53e-5; the final rounding to Q16 alone costs up to 0.5 LSB). Checked by
// the sweeps in tests/firmware/core/math/test_scalar.cpp (bounds below), measured densely:
//   function  domain                     bound    measured
//   sqrt      [0, 32767]                 0.5 LSB  0.500 LSB (exact integer square root, rounded)
//   sin, cos  [-2 pi, 2 pi]              0.6 LSB  0.520 LSB
//   sin, cos  [-32768, 32767] rad        0.6 LSB  0.521 LSB
//   atan2     |(x, y)| in [0.001, 30000] 0.55 LSB 0.500 LSB (result in [-pi, pi])
// The table in docs/firmware-core.md carries the same figures.
// Method: sqrt is a bit-by-bit integer square root of raw * 2^16 (64-bit, 32 iterations).
// sin/cos reduce the angle modulo 2*pi in Q32, fold it into [-pi/4, pi/4], and evaluate
// Taylor polynomials (to x^7 and x^8) in Q30; atan2 is a 32-step CORDIC in vectoring mode on
// operands normalised to 58 bits. All loops have fixed bounds.
#pragma once

#include "firmware/core/math/fixed.hpp"

namespace cfn::math {

// pi and friends, rounded to Q16.
inline constexpr fx::Q16 kPi = fx::Q16::from_raw(205887);
inline constexpr fx::Q16 kHalfPi = fx::Q16::from_raw(102944);
inline constexpr fx::Q16 kTwoPi = fx::Q16::from_raw(411775);

// Square root; negative input returns 0 (there is no error channel in the core).
fx::Q16 sqrt(fx::Q16 x);

// Integer square root of a 64-bit value, rounded to nearest (the kernel of sqrt; also used for
// quaternion norms). Bit by bit, at most 32 iterations.
std::uint64_t isqrt_round(std::uint64_t op);

struct SinCos {
  fx::Q16 sin;
  fx::Q16 cos;
};
// Both at once (one range reduction).
SinCos sincos(fx::Q16 angle_rad);
fx::Q16 sin(fx::Q16 angle_rad);
fx::Q16 cos(fx::Q16 angle_rad);

// Angle of the vector (x, y) in [-pi, pi]; atan2(0, 0) == 0.
fx::Q16 atan2(fx::Q16 y, fx::Q16 x);

// Wraps an angle into [-pi, pi].
fx::Q16 wrap_pi(fx::Q16 angle_rad);

}  // namespace cfn::math
