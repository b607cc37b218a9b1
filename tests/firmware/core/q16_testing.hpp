// Conversions between Q16.16 and double for the core's unit tests (host and Cortex-M7 under
// QEMU). The tests state expectations in SI units; these helpers move values across exactly
// (one LSB is kLsb), so a tolerance written as a count of LSBs means what it says.
#pragma once

#include <cmath>
#include <cstdint>

#include "firmware/core/math/fixed.hpp"
#include "firmware/core/math/vec3.hpp"

namespace cfn::testing {

constexpr double kLsb = 1.0 / 65536.0;

inline double d(fx::Q16 v) { return static_cast<double>(v.raw()) * kLsb; }
inline fx::Q16 q(double v) { return fx::Q16::from_raw(static_cast<std::int32_t>(std::lround(v * 65536.0))); }
inline math::Vec3 v3(double x, double y, double z) { return math::Vec3{q(x), q(y), q(z)}; }

}  // namespace cfn::testing
