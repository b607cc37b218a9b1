#include "firmware/core/pilot/racing_pilot.hpp"

#include "firmware/core/math/scalar.hpp"

namespace cfn::pilot {

using fx::Q16;

namespace {
RacingPilotGains common_gains() {
  RacingPilotGains g{};
  g.heading_gain = Q16::from_milli(1500);
  g.lateral_offset_gain = Q16::from_milli(800);
  g.lateral_velocity_gain = Q16::from_milli(150);
  g.speed_gain = Q16::from_milli(120);
  g.height_gain = Q16::from_milli(150);
  g.vertical_velocity_gain = Q16::from_milli(100);
  g.hover_throttle = Q16::from_milli(229);  // the simulated 5-inch quad hovers at 0.229
  g.min_cos_tilt = Q16::from_milli(500);
  return g;
}
}  // namespace

RacingPilotGains default_pid1_gains() {
  RacingPilotGains g = common_gains();
  g.target_waypoint = 0;
  g.heading_waypoint = 0;
  g.cruise_speed_m_s = Q16::from_int(5);
  g.cruise_elevator = Q16::from_milli(180);  // ~10 deg: drag at 5 m/s
  return g;
}

RacingPilotGains default_pid2_gains() {
  RacingPilotGains g = common_gains();
  g.target_waypoint = 3;
  g.heading_waypoint = 3;
  g.cruise_speed_m_s = Q16::from_int(12);
  g.cruise_elevator = Q16::from_milli(690);  // ~38 deg: drag at 12 m/s
  return g;
}

namespace {
const math::Vec3& waypoint(const PilotInput& input, std::size_t index) {
  return input.waypoints_body_m[index < kWaypointCount ? index : kWaypointCount - 1];
}
}  // namespace

ctl::Sticks fly_racing_pilot(const RacingPilotGains& gains, const PilotInput& input) {
  const math::Vec3& target = waypoint(input, gains.target_waypoint);
  const math::Vec3& heading = waypoint(input, gains.heading_waypoint);
  const math::Vec3& v = input.velocity_body_m_s;

  const Q16 heading_error = math::atan2(heading.y, heading.x);
  const Q16 desired_lateral_speed = gains.lateral_offset_gain * target.y;

  const math::Vec3 target_world = math::rotate(input.attitude, target);
  const math::Vec3 velocity_world = math::rotate(input.attitude, v);
  const Q16 cos_tilt = fx::max(math::body_up_in_world(input.attitude).z, gains.min_cos_tilt);
  const Q16 collective = gains.hover_throttle + gains.height_gain * target_world.z -
                         gains.vertical_velocity_gain * velocity_world.z;

  ctl::Sticks sticks{};
  sticks.rudder = gains.heading_gain * heading_error;
  sticks.aileron = gains.lateral_velocity_gain * (v.y - desired_lateral_speed);
  sticks.elevator = gains.cruise_elevator + gains.speed_gain * (gains.cruise_speed_m_s - v.x);
  sticks.throttle = collective / cos_tilt;
  return ctl::clamp_sticks(sticks);
}

}  // namespace cfn::pilot
