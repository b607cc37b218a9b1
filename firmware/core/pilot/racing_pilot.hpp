// The paper's two hand-tuned racing pilots (PID1 "conservative", PID2 "aggressive") as pure
// functions: 5 local waypoints in the body frame + vehicle state -> TAER sticks.
//
// One structure, two gain sets; the target waypoint and the cruise speed make the difference:
//   PID1: steers toward waypoint 1 (index 0) and holds a low speed;
//   PID2: steers toward waypoint 4 (index 3) at maximum speed.
// With t = target waypoint (body FLU, m), v = body velocity (m/s):
//   heading error  h = atan2(n.y, n.x), n = the heading waypoint, which is t for PID1 and PID2
//                                                           (rad, > 0 when n is left)
//   R = clamp(heading_gain * h)                             n left -> R > 0 (yaw left)
//   lateral: desired sideways speed vy* = lateral_offset_gain * t.y  (toward the target)
//   A = clamp(lateral_velocity_gain * (v.y - vy*))          target left -> A < 0 (bank left,
//                                                           the thrust tilts toward +y)
//   E = clamp(cruise_elevator + speed_gain * (cruise_speed - v.x))
//                                                           slow -> E > 0 (nose down, speed up);
//                                                           cruise_elevator is the tilt that
//                                                           balances drag at cruise speed
//   height error dz = (attitude * t).z (world up, m); climb rate vz = (attitude * v).z
//   T = clamp((hover_throttle + height_gain * dz - vertical_velocity_gain * vz) / cos_tilt)
//       cos_tilt = cos(roll) cos(pitch), floored at min_cos_tilt (gravity compensation).
// Every term is monotone in its input, so each gain can be tuned on its own.
#pragma once

#include <array>
#include <cstddef>

#include "firmware/core/control/sticks.hpp"
#include "firmware/core/math/quat.hpp"
#include "firmware/core/math/vec3.hpp"

namespace cfn::pilot {

inline constexpr std::size_t kWaypointCount = 5;

struct PilotInput {
  std::array<math::Vec3, kWaypointCount> waypoints_body_m;  // body FLU, nearest first
  math::Quat attitude;                                      // body -> world
  math::Vec3 velocity_body_m_s;                             // body FLU
};

struct RacingPilotGains {
  std::size_t target_waypoint;     // 0-based index into waypoints_body_m (< kWaypointCount)
  std::size_t heading_waypoint;    // the waypoint the nose points at (rudder); PID1, PID2: the target
  fx::Q16 cruise_speed_m_s;        // forward speed the pilot holds
  fx::Q16 heading_gain;            // R per rad of heading error
  fx::Q16 lateral_offset_gain;     // (m/s of desired sideways speed) per m of target offset
  fx::Q16 lateral_velocity_gain;   // A per m/s of sideways-speed error
  fx::Q16 speed_gain;              // E per m/s of forward-speed error
  fx::Q16 cruise_elevator;         // E that holds cruise_speed against drag (feedforward)
  fx::Q16 height_gain;             // T per m of target height above the vehicle
  fx::Q16 vertical_velocity_gain;  // T per m/s of climb rate
  fx::Q16 hover_throttle;          // T that holds height when level
  fx::Q16 min_cos_tilt;            // floor of the tilt compensation divisor, in (0, 1]
};

// Starting points for tuning (the lead tunes them in the simulator).
RacingPilotGains default_pid1_gains();
RacingPilotGains default_pid2_gains();

// The racing pilot law above. A waypoint index out of range uses the last waypoint.
ctl::Sticks fly_racing_pilot(const RacingPilotGains& gains, const PilotInput& input);

}  // namespace cfn::pilot
