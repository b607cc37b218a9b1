// The reference row of the results table: the time-optimal flight along a track's centerline
// for this quadrotor, the physical limit every policy is measured against.
//
// A point mass flown exactly along the curve, thrust along the body z axis: the thrust vector
// F = m a + m g z + D(v) t must satisfy |F| <= max_thrust (4 rotors) and tilt(F) <= max_tilt,
// with a = a_t t + v^2 k (k: the curve's curvature vector), D(v) = (drag_linear + drag_quadratic
// v) v the body drag (host_sim/physics). The speed profile is the classic forward-backward pass
// on a grid of step ds: the cornering limit v_lat(s) (F feasible with zero tangential thrust),
// then forward v_{i+1}^2 = v_i^2 + 2 a_max ds, then backward v_i^2 <= v_{i+1}^2 + 2 b_max ds;
// time = sum 2 ds / (v_i + v_{i+1}). Attitude and motor dynamics are not modelled (instant
// tilt), so the limit is optimistic: no policy can beat it.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <vector>

namespace cfn::physics {
struct QuadParams;
}
namespace cfn::world {
class Centerline;
struct Track;
}

namespace cfn::eval {

struct VehicleLimits {
  double mass_kg = 0.70;
  double max_thrust_n = 30.0;   // all four rotors
  double max_tilt_rad = 0.96;   // the firmware's max_angle_rad (55 deg at full stick)
  double drag_linear = 0.10;    // N per (m/s)
  double drag_quadratic = 0.029;  // N per (m/s)^2
  double gravity_m_s2 = 9.81;
  // The simulated vehicle's figures and the firmware's tilt limit at full stick.
  static VehicleLimits of(const physics::QuadParams& params, double max_tilt_rad);
};

struct SpeedProfile {
  double ds_m = 0.25;
  std::vector<double> speed_m_s;  // at s = i * ds from the start, i = 0 .. n
  double time_s = 0.0;
  double max_speed_m_s = 0.0;
  double mean_speed_m_s = 0.0;    // distance / time
};

// Time-optimal speed profile along `position(s)` (arc length s, m) from s = 0 over distance_m,
// starting at speed v0 (capped by the cornering limit), free end speed. Pure function.
SpeedProfile time_optimal_profile(const std::function<Eigen::Vector3d(double)>& position, double distance_m,
                                  const VehicleLimits& limits, double v0_m_s = 0.0, double ds_m = 0.25);

// The reference of a race on `track` (its laps, from rest at path[0], ending at the last gate of
// the last lap, as the referee times it) with the simulated vehicle's limits.
SpeedProfile reference_race(const world::Track& track, const world::Centerline& centerline,
                            const VehicleLimits& limits);

}  // namespace cfn::eval
