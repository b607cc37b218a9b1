// The reference lap's speed profile against cases with a known answer: a straight line from rest
// (constant tilt-limited acceleration; with drag, the terminal speed) and a level circle (the
// cornering speed from the tilt limit, and from the thrust limit when the tilt allows more).
#include <gtest/gtest.h>

#include "host_sim/eval/reference_lap.hpp"

#include <cmath>
#include <stdexcept>

namespace {

using cfn::eval::time_optimal_profile;
using cfn::eval::VehicleLimits;

constexpr double kG = 9.81;

VehicleLimits no_drag() {
  VehicleLimits v;  // 0.7 kg, 30 N, 55 deg
  v.drag_linear = 0.0;
  v.drag_quadratic = 0.0;
  return v;
}

Eigen::Vector3d straight(double s) { return {s, 0.0, 2.0}; }

TEST(ReferenceLap, StraightFromRestAcceleratesAtTheTiltLimit) {
  const VehicleLimits v = no_drag();
  const double a = kG * std::tan(v.max_tilt_rad);  // thrust allows 4.25 g, the tilt 1.43 g
  const double d = 100.0;
  const auto p = time_optimal_profile(straight, d, v);
  EXPECT_NEAR(p.time_s, std::sqrt(2.0 * d / a), 0.005 * std::sqrt(2.0 * d / a));
  EXPECT_NEAR(p.max_speed_m_s, std::sqrt(2.0 * a * d), 0.005 * std::sqrt(2.0 * a * d));
}

TEST(ReferenceLap, StraightWithDragReachesTheTerminalSpeed) {
  const VehicleLimits v;  // drag 0.1 v + 0.029 v^2 N against m g tan(55 deg) = 9.8 N
  const double f = v.mass_kg * kG * std::tan(v.max_tilt_rad);
  const double terminal = (-v.drag_linear + std::sqrt(v.drag_linear * v.drag_linear + 4 * v.drag_quadratic * f)) /
                          (2 * v.drag_quadratic);
  const auto p = time_optimal_profile(straight, 2000.0, v);
  EXPECT_NEAR(p.max_speed_m_s, terminal, 0.005 * terminal);
  EXPECT_NEAR(p.speed_m_s.back(), terminal, 0.005 * terminal);
}

// A level circle of radius r, flown at the cornering speed from the start.
double circle_lap_s(const VehicleLimits& v, double r) {
  const auto circle = [r](double s) { return Eigen::Vector3d(r * std::cos(s / r), r * std::sin(s / r), 3.0); };
  return time_optimal_profile(circle, 2 * M_PI * r, v, 1000.0).time_s;
}

TEST(ReferenceLap, LevelCircleAtTheTiltLimitedCorneringSpeed) {
  const VehicleLimits v = no_drag();
  const double r = 20.0;
  const double speed = std::sqrt(kG * std::tan(v.max_tilt_rad) * r);  // v^2 / r = g tan(tilt)
  EXPECT_NEAR(circle_lap_s(v, r), 2 * M_PI * r / speed, 0.005 * 2 * M_PI * r / speed);
}

TEST(ReferenceLap, LevelCircleAtTheThrustLimitedCorneringSpeedWhenTiltIsFree) {
  VehicleLimits v = no_drag();
  v.max_tilt_rad = 85.0 * M_PI / 180.0;  // tan 85 deg = 11.4 g > the thrust's 4.25 g
  const double r = 15.0;
  const double t_over_m = v.max_thrust_n / v.mass_kg;
  const double speed = std::sqrt(std::sqrt(t_over_m * t_over_m - kG * kG) * r);
  EXPECT_NEAR(circle_lap_s(v, r), 2 * M_PI * r / speed, 0.005 * 2 * M_PI * r / speed);
}

TEST(ReferenceLap, ThrustBelowWeightIsAnError) {
  VehicleLimits v;
  v.max_thrust_n = 0.5 * v.mass_kg * kG;
  EXPECT_THROW(time_optimal_profile(straight, 10.0, v), std::invalid_argument);
}

}  // namespace
