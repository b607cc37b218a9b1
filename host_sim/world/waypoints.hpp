// Ground-truth local trajectory: the perception network's training target and the PID pilots'
// input (docs/architecture.md, "Waypoints").
#pragma once

#include "host_sim/world/centerline.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>

namespace cfn::world {

inline constexpr std::size_t kWaypointCount = 5;
// Waypoint i (0-based) lies on the centerline at arc length s_progress + (i + 1) * spacing.
inline constexpr double kWaypointSpacing_m = 2.5;

// The kWaypointCount centerline points ahead of s_progress, in the vehicle's body frame (FLU, m):
// R^T (p_world - position), with R = attitude_body_to_world. Wraps across the lap's end.
std::array<Eigen::Vector3d, kWaypointCount> ground_truth_waypoints(
    const Centerline& centerline, double s_progress, const Eigen::Vector3d& position,
    const Eigen::Quaterniond& attitude_body_to_world);

}  // namespace cfn::world
