// Error on ground-truth waypoints: a pilot's tolerance to waypoint error, measured without a
// perception network. Each waypoint w (body frame) is first turned about body z so that its
// bearing atan2(y, x) becomes bearing_gain times what it was (distance and height kept: a
// bearing_gain below 1 reads every turn as gentler, more the sharper it is, as `cfn
// perception-error --detail`'s bearing bins show a network doing), then becomes
// gain .* w + offset_m + e: a
// systematic part (gain and offset per body axis, the same for the five waypoints; the
// "gain x, y, z" and "mean signed error" that `cfn perception-error --detail` measures for a
// network) and a random one. Each of the 15 random values e (5 waypoints x body x, y, z) is
// Gaussian and redrawn at every camera tick, a first-order Gauss-Markov process (AR(1)):
//   e_k = a e_{k-1} + sqrt(1 - a^2) sigma n_k,  a = exp(-dt / correlation_s),  n_k ~ N(0, 1),
// stationary with standard deviation sigma per value (the first tick draws from the stationary
// law). correlation_s = 0 draws every tick afresh (a = 0). A perception network's error is of
// this kind in its size but not in its structure (it depends on the view), so the figures this
// gives are a pilot's margin, not a prediction of a network's flight (docs/training.md).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>

#include "host_sim/learn/model.hpp"
#include "host_sim/world/waypoints.hpp"

namespace cfn::eval {

struct WaypointNoiseOptions {
  double sigma_m = 0.0;        // standard deviation per body axis and waypoint; 0 = off
  double correlation_s = 0.0;  // correlation time; 0 = independent at every tick
  Eigen::Vector3d gain = Eigen::Vector3d::Ones();       // per body axis x, y, z
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();   // per body axis x, y, z
  double bearing_gain = 1.0;                            // scales each waypoint's bearing
  bool on() const {
    return sigma_m > 0.0 || gain != Eigen::Vector3d::Ones() || !offset_m.isZero(0.0) || bearing_gain != 1.0;
  }
};

class WaypointNoise {
 public:
  // Throws std::invalid_argument naming the field for a negative or non-finite sigma or
  // correlation time, a non-finite gain or offset, or a tick that is not > 0.
  WaypointNoise(const WaypointNoiseOptions& options, double tick_s, uint64_t seed);
  // Adds this tick's error to `waypoints` (body frame, m) and advances the process.
  void apply(std::array<Eigen::Vector3d, world::kWaypointCount>& waypoints);

 private:
  WaypointNoiseOptions options_;
  double a_ = 0.0;
  learn::Rng rng_;
  bool started_ = false;
  std::array<Eigen::Vector3d, world::kWaypointCount> error_;  // zeroed by the constructor (Eigen does not)
};

}  // namespace cfn::eval
