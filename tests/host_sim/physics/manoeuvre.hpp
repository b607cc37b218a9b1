// A deterministic aggressive manoeuvre for the physics tests, the convergence measurement and
// the benchmark: a closed-loop attitude + altitude controller tracking banks of +-57 deg at
// 1 Hz, pitches of +-46 deg at 0.7 Hz, yaw swings of +-2 rad and climbs/dives of +-5 m,
// sampled once per control period (zero-order hold).
#pragma once

#include "host_sim/physics/quadrotor.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace cfn::physics::testing {

constexpr double kPi = 3.14159265358979323846;
constexpr double kManoeuvreAltitudeM = 20.0;

// Motor commands that produce collective thrust `thrust_n` (body z) and body torque `torque`
// (N m): the inverse of the quad-X map in quadrotor.cpp, clamped to [0, 1].
inline std::array<double, 4> mix(const QuadParams& p, double thrust_n,
                                 const Eigen::Vector3d& torque) {
  constexpr std::array<double, 4> x{+1, +1, -1, -1};
  constexpr std::array<double, 4> y{+1, -1, -1, +1};
  constexpr std::array<double, 4> spin{+1, -1, +1, -1};
  const double d = p.arm_m / std::sqrt(2.0);
  std::array<double, 4> cmd{};
  for (int i = 0; i < 4; ++i) {
    const double t = thrust_n / 4 + torque.x() * y[i] / (4 * d) - torque.y() * x[i] / (4 * d) +
                     torque.z() * spin[i] / (4 * p.yaw_torque_per_thrust_m);
    cmd[i] = std::clamp(t / p.max_thrust_n, 0.0, 1.0);
  }
  return cmd;
}

// Commands for the manoeuvre at time t_s given the measured state.
inline std::array<double, 4> manoeuvre_commands(const QuadParams& p, const RigidState& s,
                                                double t_s) {
  const double roll = 1.0 * std::sin(2 * kPi * 1.0 * t_s);
  const double pitch = 0.8 * std::sin(2 * kPi * 0.7 * t_s + 0.5);
  const double yaw = 2.0 * std::sin(2 * kPi * 0.5 * t_s);
  const Eigen::Quaterniond desired = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                     Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                     Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  Eigen::Quaterniond err = s.attitude.conjugate() * desired;  // body frame
  if (err.w() < 0) err.coeffs() = -err.coeffs();
  const Eigen::Vector3d att_err = 2.0 * err.vec();
  constexpr double kp = 144.0;  // natural frequency 12 rad/s, critically damped
  constexpr double kd = 24.0;
  const Eigen::Vector3d alpha = kp * att_err - kd * s.angular_velocity_body_rad_s;
  const Eigen::Vector3d torque = p.inertia_kg_m2.cwiseProduct(alpha);

  const double up = (s.attitude * Eigen::Vector3d::UnitZ()).z();
  const double altitude = kManoeuvreAltitudeM + 5.0 * std::sin(2 * kPi * 0.3 * t_s);
  const double accel_z = 9.0 * (altitude - s.position_m.z()) - 6.0 * s.velocity_world_m_s.z();
  const double thrust = p.mass_kg * (p.gravity_m_s2 + accel_z) / std::max(up, 0.3);
  return mix(p, thrust, torque);
}

// Flies the manoeuvre for duration_s with commands updated every control_period_s and the
// physics stepped `substeps` times per control period; on_sample(k, state) after period k.
template <typename OnSample>
void fly_manoeuvre(Quadrotor& quad, double duration_s, double control_period_s, int substeps,
                   OnSample&& on_sample) {
  const QuadParams& p = quad.params();
  quad.reset(Eigen::Vector3d(0, 0, kManoeuvreAltitudeM), 0.0, true);
  const double t0 = quad.time_s();
  const long periods = std::lround(duration_s / control_period_s);
  for (long k = 0; k < periods; ++k) {
    const auto cmd = manoeuvre_commands(p, quad.state(), quad.time_s() - t0);
    for (int j = 0; j < substeps; ++j) quad.step(cmd, control_period_s / substeps);
    on_sample(k, quad.state());
  }
}

}  // namespace cfn::physics::testing
