#include "firmware/core/math/quat.hpp"

#include <cstdint>

#include "firmware/core/math/scalar.hpp"

namespace cfn::math {
namespace {

using fx::Q16;
using fx::detail::round_div;
using fx::detail::round_shift;
using fx::detail::saturate_i32;

constexpr std::int64_t p(Q16 a, Q16 b) { return static_cast<std::int64_t>(a.raw()) * b.raw(); }
constexpr Q16 q16_from_q32(std::int64_t acc) { return Q16::from_raw(saturate_i32(round_shift(acc, 16))); }

}  // namespace

Quat multiply(const Quat& a, const Quat& b) {
  return Quat{q16_from_q32(p(a.w, b.w) - p(a.x, b.x) - p(a.y, b.y) - p(a.z, b.z)),
              q16_from_q32(p(a.w, b.x) + p(a.x, b.w) + p(a.y, b.z) - p(a.z, b.y)),
              q16_from_q32(p(a.w, b.y) - p(a.x, b.z) + p(a.y, b.w) + p(a.z, b.x)),
              q16_from_q32(p(a.w, b.z) + p(a.x, b.y) - p(a.y, b.x) + p(a.z, b.w))};
}

Quat normalized(const Quat& q) {
  // Squared norm in Q32 (exact); its integer square root is the norm in raw Q16 units.
  const std::uint64_t n2 = static_cast<std::uint64_t>(p(q.w, q.w) + p(q.x, q.x) + p(q.y, q.y) + p(q.z, q.z));
  const std::int64_t norm = static_cast<std::int64_t>(isqrt_round(n2));
  if (norm == 0) return Quat::identity();
  const std::int64_t sign = q.w.raw() < 0 ? -1 : 1;
  auto unit = [&](Q16 c) {
    return Q16::from_raw(saturate_i32(round_div(sign * static_cast<std::int64_t>(c.raw()) * Q16::kOneRaw, norm)));
  };
  return Quat{unit(q.w), unit(q.x), unit(q.y), unit(q.z)};
}

Vec3 rotate(const Quat& q, const Vec3& v) {
  // R = (n^2 I + 2 w [u]x + 2 [u]x^2) / n^2 with u = (x, y, z), n = |q|, built exactly in Q32.
  // Dividing by the exact n^2 removes the error a quantised (not quite unit) quaternion would
  // otherwise add as a scale factor.
  const std::int64_t ww = p(q.w, q.w), xx = p(q.x, q.x), yy = p(q.y, q.y), zz = p(q.z, q.z);
  const std::int64_t xy = p(q.x, q.y), xz = p(q.x, q.z), yz = p(q.y, q.z);
  const std::int64_t wx = p(q.w, q.x), wy = p(q.w, q.y), wz = p(q.w, q.z);
  const std::int64_t n2 = ww + xx + yy + zz;
  if (n2 == 0) return v;
  // Entries and n^2 are rounded to Q24 so the product with a Q16 vector fits 64 bits (entries
  // of a quaternion with |q| <= 2 stay below 2^27, vector raw < 2^31, three terms: < 2^60).
  const std::int64_t m[3][3] = {
      {n2 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)},
      {2 * (xy + wz), n2 - 2 * (xx + zz), 2 * (yz - wx)},
      {2 * (xz - wy), 2 * (yz + wx), n2 - 2 * (xx + yy)}};
  const std::int64_t n2_q24 = round_shift(n2, 8);
  if (n2_q24 == 0) return v;
  const std::int64_t vin[3] = {v.x.raw(), v.y.raw(), v.z.raw()};
  Q16 out[3];
  for (int r = 0; r < 3; ++r) {
    std::int64_t acc = 0;
    for (int c = 0; c < 3; ++c) acc += round_shift(m[r][c], 8) * vin[c];  // Q24 * Q16 = Q40
    out[r] = Q16::from_raw(saturate_i32(round_div(acc, n2_q24)));      // Q40 / Q24 = Q16
  }
  return Vec3{out[0], out[1], out[2]};
}

Vec3 rotate_inverse(const Quat& q, const Vec3& v) { return rotate(conjugate(q), v); }

Vec3 body_up_in_world(const Quat& q) {
  return Vec3{q16_from_q32(2 * (p(q.x, q.z) + p(q.w, q.y))), q16_from_q32(2 * (p(q.y, q.z) - p(q.w, q.x))),
              q16_from_q32((std::int64_t{1} << 32) - 2 * (p(q.x, q.x) + p(q.y, q.y)))};
}

Euler to_euler(const Quat& q) {
  // Standard Z-Y-X extraction; the pitch uses atan2(s, sqrt(1 - s^2)) instead of asin so only
  // atan2 and sqrt are needed, and s is clamped to [-1, 1] against rounding.
  const Q16 roll = atan2(q16_from_q32(2 * (p(q.w, q.x) + p(q.y, q.z))),
                         q16_from_q32((std::int64_t{1} << 32) - 2 * (p(q.x, q.x) + p(q.y, q.y))));
  const Q16 s = fx::clamp(q16_from_q32(2 * (p(q.w, q.y) - p(q.z, q.x))), -Q16::one(), Q16::one());
  const Q16 pitch = atan2(s, sqrt(Q16::one() - s * s));
  const Q16 yaw = atan2(q16_from_q32(2 * (p(q.w, q.z) + p(q.x, q.y))),
                        q16_from_q32((std::int64_t{1} << 32) - 2 * (p(q.y, q.y) + p(q.z, q.z))));
  return Euler{roll, pitch, yaw};
}

Quat from_euler(const Euler& e) {
  const Q16 half = Q16::from_ratio(1, 2);
  const SinCos r = sincos(e.roll_rad * half);
  const SinCos pt = sincos(e.pitch_rad * half);
  const SinCos y = sincos(e.yaw_rad * half);
  // q = q_yaw * q_pitch * q_roll, expanded; products of three Q16 factors rounded once.
  auto t3 = [](Q16 a, Q16 b, Q16 c) { return p(a, b) * c.raw(); };  // Q48, |.| <= 2^48
  auto out = [](std::int64_t q48) { return Q16::from_raw(saturate_i32(round_shift(q48, 32))); };
  return Quat{out(t3(r.cos, pt.cos, y.cos) + t3(r.sin, pt.sin, y.sin)),
              out(t3(r.sin, pt.cos, y.cos) - t3(r.cos, pt.sin, y.sin)),
              out(t3(r.cos, pt.sin, y.cos) + t3(r.sin, pt.cos, y.sin)),
              out(t3(r.cos, pt.cos, y.sin) - t3(r.sin, pt.sin, y.cos))};
}

}  // namespace cfn::math
