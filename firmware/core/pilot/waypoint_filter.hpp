// The perception waypoints between camera frames, and across them: a small fixed-gain filter
// (an alpha filter with a motion model) that the node runs on the perception CNN's output.
//
// Why: the CNN answers at the camera rate (60 Hz) while the pilots fly at 500 Hz, and each
// frame's answer carries its own error. Without the filter the pilots fly each answer, held in
// the body frame, until the next frame. With it:
//  - predict (every firmware step): the estimate moves as the local waypoints move. A local
//    waypoint lies a fixed arc length ahead of the vehicle's progress, so in the world it slides
//    along the track at the vehicle's along-track speed: with the offsets o_i = waypoint i -
//    vehicle in world axes, v the vehicle's world velocity and t_i the track's direction at
//    waypoint i (from the estimate's own chain of waypoints, spacing_m apart),
//        d o_i / dt = t_i (v . t_0) - v.
//    On a straight this is the vehicle's sideways drift; in a steady turn it turns the offsets
//    with the track. Rotations of the body cost nothing: the estimate is kept in world axes and
//    read out through the current attitude.
//  - correct (each new frame): o_i += gain (measured_i - o_i), the measurement taken into world
//    axes with the attitude of its frame. gain 1 keeps only the newest frame (its waypoints are
//    then still carried through the motion between frames).
//  - A measurement whose nearest waypoint is more than restart_distance from the estimate's (the
//    host put the vehicle back on the track, or the filter had no estimate) restarts it there.
// Firmware rules: no heap, no floating point, fixed capacity, bounded loops.
#pragma once

#include "firmware/core/math/fixed.hpp"
#include "firmware/core/math/quat.hpp"
#include "firmware/core/math/vec3.hpp"
#include "firmware/core/pilot/racing_pilot.hpp"

#include <array>
#include <cstdint>

namespace cfn::pilot {

// Off by default: flown on the held-out and then the test tracks it gained nothing measurable
// (docs/training.md, "The waypoint filter, flown"). Off flies each frame's answer held in body
// axes; 0.5 is the gain measured best on the held-out tracks.
struct WaypointFilterConfig {
  bool enabled = false;
  fx::Q16 gain = fx::Q16::from_ratio(1, 2);                // weight of a new frame, in (0, 1]
  fx::Q16 restart_distance_m = fx::Q16::from_int(2);       // |measured - estimate| of waypoint 1 (L1)
  fx::Q16 spacing_m = fx::Q16::from_milli(2500);           // arc length between waypoints
  std::uint32_t coast_limit_us = 50000;                    // how long the estimate flies without a frame
};

using WaypointSet = std::array<math::Vec3, kWaypointCount>;

class WaypointFilter {
 public:
  explicit WaypointFilter(const WaypointFilterConfig& config = {})
      : config_(config), half_gap_(fx::Q16::one() / (config.spacing_m * fx::Q16::from_int(2))) {}

  const WaypointFilterConfig& config() const { return config_; }
  void reset() { has_estimate_ = false; }
  bool has_estimate() const { return has_estimate_; }

  // Moves the estimate through dt_us of the vehicle's motion (no-op without an estimate).
  void predict(const math::Quat& attitude, const math::Vec3& velocity_body_m_s, std::uint32_t dt_us);
  // Blends in one frame's waypoints (body axes of the frame's attitude). Returns true when the
  // estimate restarted at the measurement.
  bool correct(const WaypointSet& measured_body_m, const math::Quat& attitude);
  // The estimate in the body axes of `attitude`.
  WaypointSet body(const math::Quat& attitude) const;

 private:
  WaypointFilterConfig config_;
  fx::Q16 half_gap_;  // 1 / (2 spacing): the differences' scale, fixed by the config
  WaypointSet offset_world_m_{};  // waypoint - vehicle, world axes
  bool has_estimate_ = false;
};

}  // namespace cfn::pilot
