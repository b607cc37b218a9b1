#include "host_sim/eval/waypoint_noise.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cfn::eval {
namespace {

void require_non_negative(double v, const char* name) {
  if (!(v >= 0.0) || !std::isfinite(v))
    throw std::invalid_argument(std::string("waypoint noise: ") + name + " must be finite and >= 0 (got " +
                                std::to_string(v) + ")");
}

}  // namespace

WaypointNoise::WaypointNoise(const WaypointNoiseOptions& options, double tick_s, uint64_t seed)
    : options_(options), rng_(seed * 0xD1B54A32D192ED03ULL + 0x5eed) {
  require_non_negative(options.sigma_m, "sigma_m");
  require_non_negative(options.correlation_s, "correlation_s");
  if (!options.gain.allFinite()) throw std::invalid_argument("waypoint noise: gain must be finite");
  if (!options.offset_m.allFinite()) throw std::invalid_argument("waypoint noise: offset_m must be finite");
  if (!std::isfinite(options.bearing_gain)) throw std::invalid_argument("waypoint noise: bearing_gain must be finite");
  if (!(tick_s > 0.0) || !std::isfinite(tick_s)) throw std::invalid_argument("waypoint noise: tick_s must be > 0");
  for (auto& e : error_) e.setZero();
  a_ = options.correlation_s > 0.0 ? std::exp(-tick_s / options.correlation_s) : 0.0;
}

void WaypointNoise::apply(std::array<Eigen::Vector3d, world::kWaypointCount>& waypoints) {
  if (!options_.on()) return;
  const double fresh = started_ ? std::sqrt(1.0 - a_ * a_) : 1.0;  // the first draw is stationary
  const double keep = started_ ? a_ : 0.0;
  for (std::size_t w = 0; w < waypoints.size(); ++w) {
    for (int i = 0; i < 3; ++i) error_[w][i] = keep * error_[w][i] + fresh * options_.sigma_m * rng_.normal();
    Eigen::Vector3d p = waypoints[w];
    if (options_.bearing_gain != 1.0) {
      const double range = std::hypot(p.x(), p.y());
      const double bearing = options_.bearing_gain * std::atan2(p.y(), p.x());
      p.x() = range * std::cos(bearing);
      p.y() = range * std::sin(bearing);
    }
    waypoints[w] = p.cwiseProduct(options_.gain) + options_.offset_m + error_[w];
  }
  started_ = true;
}

}  // namespace cfn::eval
