#include "host_sim/eval/reference_lap.hpp"

#include "host_sim/physics/quadrotor.hpp"
#include "host_sim/world/centerline.hpp"
#include "host_sim/world/track.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cfn::eval {
namespace {

constexpr double kHalfChord_m = 1.0;  // curvature from the circle over +-1 m (the spline is C1)
constexpr int kBisections = 48;

struct Local {
  Eigen::Vector3d tangent, curvature;  // unit; 1/m, pointing to the turn's centre
};

Local local_geometry(const std::function<Eigen::Vector3d(double)>& position, double s) {
  const Eigen::Vector3d a = position(s - kHalfChord_m), b = position(s), c = position(s + kHalfChord_m);
  Local l;
  l.tangent = (c - a).normalized();
  l.curvature = (a - 2.0 * b + c) / (kHalfChord_m * kHalfChord_m);
  l.curvature -= l.curvature.dot(l.tangent) * l.tangent;  // keep only the normal part
  return l;
}

double drag_n(const VehicleLimits& v, double speed) { return (v.drag_linear + v.drag_quadratic * speed) * speed; }

// Can the thrust vector give tangential acceleration a_t at speed v?
bool feasible(const VehicleLimits& lim, const Local& l, double v, double a_t) {
  const Eigen::Vector3d f = lim.mass_kg * (a_t * l.tangent + v * v * l.curvature) +
                            lim.mass_kg * lim.gravity_m_s2 * Eigen::Vector3d::UnitZ() + drag_n(lim, v) * l.tangent;
  const double n = f.norm();
  return n <= lim.max_thrust_n && f.z() >= n * std::cos(lim.max_tilt_rad);
}

// Largest (sign +1) or most negative (sign -1) tangential acceleration at speed v; the
// feasible set of a_t is an interval (a line through a convex set) containing the coasting
// value -D(v)/m whenever v is within the cornering limit.
double extreme_accel(const VehicleLimits& lim, const Local& l, double v, double sign) {
  const double coast = -drag_n(lim, v) / lim.mass_kg;
  if (!feasible(lim, l, v, coast)) return coast;
  double in = coast, out = coast + sign * 20.0 * lim.gravity_m_s2;
  if (feasible(lim, l, v, out)) return out;
  for (int i = 0; i < kBisections; ++i) {
    const double mid = 0.5 * (in + out);
    (feasible(lim, l, v, mid) ? in : out) = mid;
  }
  return in;
}

// Cornering limit: the largest v with F = m v^2 k + m g z feasible (monotone in v: a ray from
// the hover thrust, which is feasible, out of a convex set).
double cornering_limit(const VehicleLimits& lim, const Local& l) {
  constexpr double kCap = 200.0;  // m/s: "no limit" on a straight
  if (feasible(lim, l, kCap, -drag_n(lim, kCap) / lim.mass_kg)) return kCap;
  double in = 0.0, out = kCap;
  for (int i = 0; i < kBisections; ++i) {
    const double mid = 0.5 * (in + out);
    (feasible(lim, l, mid, -drag_n(lim, mid) / lim.mass_kg) ? in : out) = mid;
  }
  return in;
}

}  // namespace

VehicleLimits VehicleLimits::of(const physics::QuadParams& p, double max_tilt_rad) {
  VehicleLimits v;
  v.mass_kg = p.mass_kg;
  v.max_thrust_n = 4.0 * p.max_thrust_n;
  v.max_tilt_rad = max_tilt_rad;
  v.drag_linear = p.drag_linear;
  v.drag_quadratic = p.drag_quadratic;
  v.gravity_m_s2 = p.gravity_m_s2;
  return v;
}

SpeedProfile time_optimal_profile(const std::function<Eigen::Vector3d(double)>& position, double distance_m,
                                  const VehicleLimits& lim, double v0_m_s, double ds_m) {
  if (!(distance_m > 0) || !(ds_m > 0)) throw std::invalid_argument("time_optimal_profile: distance and ds must be > 0");
  if (lim.max_thrust_n <= lim.mass_kg * lim.gravity_m_s2) {
    throw std::invalid_argument("time_optimal_profile: thrust " + std::to_string(lim.max_thrust_n) +
                                " N does not lift the weight");
  }
  const std::size_t n = static_cast<std::size_t>(std::ceil(distance_m / ds_m));
  SpeedProfile p;
  p.ds_m = distance_m / static_cast<double>(n);
  std::vector<Local> geo(n + 1);
  std::vector<double> v_lat(n + 1);
  for (std::size_t i = 0; i <= n; ++i) {
    geo[i] = local_geometry(position, static_cast<double>(i) * p.ds_m);
    v_lat[i] = cornering_limit(lim, geo[i]);
  }
  std::vector<double>& v = p.speed_m_s;
  v.assign(n + 1, 0.0);
  v[0] = std::min(v0_m_s, v_lat[0]);
  for (std::size_t i = 0; i < n; ++i) {  // forward: accelerate as hard as the thrust allows
    const double a = extreme_accel(lim, geo[i], v[i], +1.0);
    v[i + 1] = std::min(v_lat[i + 1], std::sqrt(std::max(0.0, v[i] * v[i] + 2.0 * a * p.ds_m)));
  }
  for (std::size_t i = n; i-- > 0;) {  // backward: brake in time for what comes
    const double b = -extreme_accel(lim, geo[i + 1], v[i + 1], -1.0);
    v[i] = std::min(v[i], std::sqrt(v[i + 1] * v[i + 1] + 2.0 * std::max(0.0, b) * p.ds_m));
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double mean = 0.5 * (v[i] + v[i + 1]);
    if (mean <= 0) throw std::runtime_error("time_optimal_profile: the vehicle cannot move at s = " +
                                            std::to_string(static_cast<double>(i) * p.ds_m) + " m");
    p.time_s += p.ds_m / mean;
    p.max_speed_m_s = std::max(p.max_speed_m_s, v[i + 1]);
  }
  p.mean_speed_m_s = distance_m / p.time_s;
  return p;
}

SpeedProfile reference_race(const world::Track& track, const world::Centerline& centerline,
                            const VehicleLimits& limits) {
  double last_gate_s = -1.0;
  for (std::size_t i = 0; i < track.path.size(); ++i) {
    if (track.path[i].gate) last_gate_s = std::max(last_gate_s, centerline.point_s(i));
  }
  if (last_gate_s <= 0) throw std::runtime_error("reference_race: track " + track.name + " has no gate");
  const double distance = (track.laps - 1) * centerline.length() + last_gate_s;
  return time_optimal_profile([&](double s) { return centerline.position(s); }, distance, limits);
}

}  // namespace cfn::eval
