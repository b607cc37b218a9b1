#include "host_sim/eval/perturbed_view.hpp"

#include <cmath>

#include "host_sim/eval/scene.hpp"
#include "host_sim/learn/model.hpp"
#include "host_sim/world/gate.hpp"
#include "host_sim/world/track.hpp"

namespace cfn::eval {

DisplacedPose displace(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& attitude,
                       const ViewOffset& offset) {
  const Eigen::Quaterniond q = attitude.normalized();
  Eigen::Vector3d left = q * Eigen::Vector3d::UnitY();
  left.z() = 0.0;
  if (left.norm() < 1e-6) {
    // Body y vertical (rolled 90 degrees): use the heading's left instead.
    Eigen::Vector3d fwd = q * Eigen::Vector3d::UnitX();
    left = Eigen::Vector3d(-fwd.y(), fwd.x(), 0.0);
  }
  left.normalize();
  DisplacedPose p;
  p.position_m = position_m + offset.lateral_m * left + Eigen::Vector3d(0.0, 0.0, offset.height_m);
  p.position_m.z() = std::max(p.position_m.z(), kMinViewHeight_m);
  p.attitude = (Eigen::AngleAxisd(offset.yaw_rad, Eigen::Vector3d::UnitZ()) * q).normalized();
  return p;
}

ViewOffset draw_offset(const ViewRanges& r, uint64_t seed, uint64_t index) {
  learn::Rng rng(seed * 0x9E3779B97F4A7C15ULL + index);
  auto sym = [&](double range) { return (2.0 * rng.uniform() - 1.0) * range; };
  ViewOffset o;
  o.lateral_m = sym(r.lateral_m);
  o.height_m = sym(r.height_m);
  o.yaw_rad = sym(r.yaw_deg) * M_PI / 180.0;
  return o;
}

PerturbedView render_perturbed_view(const render::Camera& camera, const world::Centerline& centerline,
                                    double progress_s, const Eigen::Vector3d& position_m,
                                    const Eigen::Quaterniond& attitude, double t_s, const ViewOffset& offset) {
  const DisplacedPose p = displace(position_m, attitude, offset);
  PerturbedView v;
  const cv::Mat gray = camera.render_gray(p.position_m, p.attitude, t_s);
  v.frame.assign(gray.datastart, gray.dataend);
  v.waypoints_body = world::ground_truth_waypoints(centerline, progress_s, p.position_m, p.attitude);
  return v;
}

TrackViews::TrackViews(const std::filesystem::path& track_file, const std::string& condition, uint64_t seed,
                       render::NetworkInput input, double uptilt_deg, int supersample) {
  const world::Track track = world::load_track(track_file);
  centerline_ = std::make_unique<world::Centerline>(track.points());
  const std::vector<world::Gate> gates = world::make_gates(track, *centerline_);
  render::CameraParams params;
  params.network_input = input;
  params.uptilt_deg = uptilt_deg;
  params.supersample = supersample;
  camera_ = std::make_unique<render::Camera>(scene_of(track, *centerline_, gates), params,
                                             render::parse_condition(condition), seed);
}

}  // namespace cfn::eval
