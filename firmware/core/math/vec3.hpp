// 3-vectors of fx::Q16 (the unit is the quantity's: m, m/s, rad/s, m/s^2). Saturating like Q16.
#pragma once

#include "firmware/core/math/fixed.hpp"

namespace cfn::math {

struct Vec3 {
  fx::Q16 x;
  fx::Q16 y;
  fx::Q16 z;

  friend constexpr Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend constexpr Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend constexpr Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
  friend constexpr Vec3 operator*(const Vec3& a, fx::Q16 s) { return {a.x * s, a.y * s, a.z * s}; }
  friend constexpr Vec3 operator*(fx::Q16 s, const Vec3& a) { return a * s; }
  friend constexpr bool operator==(const Vec3& a, const Vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
  friend constexpr bool operator!=(const Vec3& a, const Vec3& b) { return !(a == b); }
};

// Dot product with one rounding at the end (64-bit accumulation).
constexpr fx::Q16 dot(const Vec3& a, const Vec3& b) {
  const std::int64_t acc = static_cast<std::int64_t>(a.x.raw()) * b.x.raw() +
                           static_cast<std::int64_t>(a.y.raw()) * b.y.raw() +
                           static_cast<std::int64_t>(a.z.raw()) * b.z.raw();
  return fx::Q16::from_raw(fx::detail::saturate_i32(fx::detail::round_shift(acc, 16)));
}

// Cross product, each component rounded once.
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  auto det = [](fx::Q16 p, fx::Q16 q, fx::Q16 r, fx::Q16 s) {
    const std::int64_t acc = static_cast<std::int64_t>(p.raw()) * q.raw() - static_cast<std::int64_t>(r.raw()) * s.raw();
    return fx::Q16::from_raw(fx::detail::saturate_i32(fx::detail::round_shift(acc, 16)));
  };
  return {det(a.y, b.z, a.z, b.y), det(a.z, b.x, a.x, b.z), det(a.x, b.y, a.y, b.x)};
}

}  // namespace cfn::math
