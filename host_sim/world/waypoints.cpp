#include "host_sim/world/waypoints.hpp"

namespace cfn::world {

std::array<Eigen::Vector3d, kWaypointCount> ground_truth_waypoints(
    const Centerline& centerline, double s_progress, const Eigen::Vector3d& position,
    const Eigen::Quaterniond& attitude_body_to_world) {
  const Eigen::Matrix3d world_to_body = attitude_body_to_world.normalized().toRotationMatrix().transpose();
  std::array<Eigen::Vector3d, kWaypointCount> out;
  for (std::size_t i = 0; i < kWaypointCount; ++i) {
    const double s = s_progress + static_cast<double>(i + 1) * kWaypointSpacing_m;
    out[i] = world_to_body * (centerline.position(s) - position);
  }
  return out;
}

}  // namespace cfn::world
