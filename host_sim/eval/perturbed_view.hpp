// Perturbed camera views (the paper's extra training views): the same moment of a race seen
// from a camera displaced sideways, in height and in yaw, labelled with the ground-truth
// waypoints recomputed for the displaced vehicle. Without them the perception network only
// ever sees the pilots' own, well-centred path, never what a drifting vehicle sees.
//
// A displacement (ViewOffset), applied to a vehicle pose (position, attitude body -> world):
//  - lateral_m: along the vehicle's horizontal left direction (body +y with its vertical part
//    removed, normalised); > 0 moves the camera to the left;
//  - height_m: along world +z; the displaced camera is kept at least kMinViewHeight_m above
//    the ground;
//  - yaw_rad: a rotation about world +z (> 0 turns the nose left), roll and pitch unchanged.
// The waypoints of the displaced view are the same centerline points ahead of the same
// progress (world::ground_truth_waypoints with the displaced pose).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "host_sim/render/camera.hpp"
#include "host_sim/world/centerline.hpp"
#include "host_sim/world/waypoints.hpp"

namespace cfn::eval {

inline constexpr double kMinViewHeight_m = 0.3;

struct ViewOffset {
  double lateral_m = 0.0;
  double height_m = 0.0;
  double yaw_rad = 0.0;
};

// Offsets are drawn uniformly in [-range, +range] per axis (docs/training.md).
struct ViewRanges {
  double lateral_m = 1.5;
  double height_m = 0.75;
  double yaw_deg = 20.0;
};

struct DisplacedPose {
  Eigen::Vector3d position_m;
  Eigen::Quaterniond attitude;
};

DisplacedPose displace(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& attitude,
                       const ViewOffset& offset);

// Offset number `index` of a seeded sequence (the same on every platform).
ViewOffset draw_offset(const ViewRanges& ranges, uint64_t seed, uint64_t index);

struct PerturbedView {
  std::vector<uint8_t> frame;  // 64x48 gray, row-major (Camera::render_gray)
  std::array<Eigen::Vector3d, world::kWaypointCount> waypoints_body{};  // displaced body frame
};

// Renders the displaced camera at simulated time t_s and recomputes its waypoints.
PerturbedView render_perturbed_view(const render::Camera& camera, const world::Centerline& centerline,
                                    double progress_s, const Eigen::Vector3d& position_m,
                                    const Eigen::Quaterniond& attitude, double t_s, const ViewOffset& offset);

// A track's camera and centerline as a race builds them (same scene, condition and noise
// seed), for rendering perturbed views beside that race.
class TrackViews {
 public:
  TrackViews(const std::filesystem::path& track_file, const std::string& condition, uint64_t seed,
             render::NetworkInput input = render::kShippedPerceptionInput,
             double uptilt_deg = render::kShippedCameraUptiltDeg,
             int supersample = render::kShippedSupersample);
  const render::Camera& camera() const { return *camera_; }
  const world::Centerline& centerline() const { return *centerline_; }

 private:
  std::unique_ptr<world::Centerline> centerline_;
  std::unique_ptr<render::Camera> camera_;
};

}  // namespace cfn::eval
