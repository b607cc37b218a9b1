// Noise on ground-truth waypoints: a pilot's tolerance to waypoint error, measured without a
// perception network. Each of the 15 waypoint values (5 waypoints x body x, y, z) gets its own
// Gaussian error at every camera tick, a first-order Gauss-Markov process (AR(1)):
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
  bool on() const { return sigma_m > 0.0; }
};

class WaypointNoise {
 public:
  // Throws std::invalid_argument naming the field for a negative or non-finite option or tick.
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
