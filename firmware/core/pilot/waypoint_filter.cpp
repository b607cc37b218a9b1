#include "firmware/core/pilot/waypoint_filter.hpp"

namespace cfn::pilot {
namespace {

fx::Q16 l1(const math::Vec3& v) { return fx::abs(v.x) + fx::abs(v.y) + fx::abs(v.z); }

// v * dt_us / 1e6, one rounding per component (64-bit: |v| < 32768, dt_us < 2^32).
math::Vec3 times_us(const math::Vec3& v, std::uint32_t dt_us) {
  const auto one = [dt_us](fx::Q16 c) {
    const std::int64_t p = static_cast<std::int64_t>(c.raw()) * static_cast<std::int64_t>(dt_us);
    const std::int64_t half = p >= 0 ? 500000 : -500000;
    return fx::Q16::from_raw(fx::detail::saturate_i32((p + half) / 1000000));
  };
  return {one(v.x), one(v.y), one(v.z)};
}

}  // namespace

void WaypointFilter::predict(const math::Quat& attitude, const math::Vec3& velocity_body_m_s,
                             std::uint32_t dt_us) {
  if (!has_estimate_ || dt_us == 0U) return;
  const math::Vec3 v = math::rotate(attitude, velocity_body_m_s);
  const WaypointSet& o = offset_world_m_;
  // The track's direction at each waypoint, from the estimate's own chain (unit length when
  // its spacing is the track's): central differences inside, second-order one-sided ones at the
  // two ends (a plain chord there would point half a spacing off: tenths of a metre per second
  // in a 20 m turn).
  WaypointSet dir{};
  const fx::Q16 three = fx::Q16::from_int(3);
  const fx::Q16 four = fx::Q16::from_int(4);
  constexpr std::size_t kLast = kWaypointCount - 1;
  dir[0] = (o[1] * four - o[0] * three - o[2]) * half_gap_;
  for (std::size_t i = 1; i < kLast; ++i) dir[i] = (o[i + 1] - o[i - 1]) * half_gap_;
  dir[kLast] = (o[kLast] * three - o[kLast - 1] * four + o[kLast - 2]) * half_gap_;
  const fx::Q16 along = math::dot(v, dir[0]);  // the vehicle's along-track speed
  for (std::size_t i = 0; i < kWaypointCount; ++i)
    offset_world_m_[i] = offset_world_m_[i] + times_us(dir[i] * along - v, dt_us);
}

bool WaypointFilter::correct(const WaypointSet& measured_body_m, const math::Quat& attitude) {
  WaypointSet m{};
  for (std::size_t i = 0; i < kWaypointCount; ++i) m[i] = math::rotate(attitude, measured_body_m[i]);
  const bool restart = !has_estimate_ || l1(m[0] - offset_world_m_[0]) > config_.restart_distance_m;
  for (std::size_t i = 0; i < kWaypointCount; ++i)
    offset_world_m_[i] = restart ? m[i] : offset_world_m_[i] + (m[i] - offset_world_m_[i]) * config_.gain;
  has_estimate_ = true;
  return restart;
}

WaypointSet WaypointFilter::body(const math::Quat& attitude) const {
  WaypointSet out{};
  for (std::size_t i = 0; i < kWaypointCount; ++i) out[i] = math::rotate_inverse(attitude, offset_world_m_[i]);
  return out;
}

}  // namespace cfn::pilot
