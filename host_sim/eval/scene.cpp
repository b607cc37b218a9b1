#include "host_sim/eval/scene.hpp"

#include <cmath>

namespace cfn::eval {
namespace {

Eigen::Vector3d ground_left(const world::Centerline& c, double s) {
  Eigen::Vector3d t = c.tangent(s);
  t.z() = 0.0;
  if (t.norm() < 1e-9) return Eigen::Vector3d::UnitY();
  t.normalize();
  return {-t.y(), t.x(), 0.0};
}

}  // namespace

render::Scene scene_of(const world::Track& track, const world::Centerline& centerline,
                       const std::vector<world::Gate>& gates) {
  render::Scene scene;
  for (const auto& g : gates) {
    render::GateGeometry geo;
    geo.center = g.center;
    geo.normal = g.normal;
    geo.right = g.right;
    geo.up = g.up;
    geo.width_m = g.width_m;
    geo.height_m = g.height_m;
    geo.frame_thickness_m = world::kGateFrameThickness_m;
    scene.gates.push_back(geo);
  }
  const int n = std::max(1, static_cast<int>(std::floor(centerline.length() / kMarkerSpacing_m)));
  for (int i = 0; i < n; ++i) {
    const double s = centerline.length() * i / n;
    Eigen::Vector3d p = centerline.position(s);
    p.z() = 0.0;
    const Eigen::Vector3d off = ground_left(centerline, s) * track.corridor_half_width_m;
    scene.left_markers.push_back(p + off);
    scene.right_markers.push_back(p - off);
  }
  render::fit_field_to_content(scene);  // the stadium must stand around the whole course
  return scene;
}

PlotTrack plot_track_of(const world::Track& track, const world::Centerline& centerline,
                        const std::vector<world::Gate>& gates) {
  PlotTrack plot;
  plot.corridor_half_width_m = track.corridor_half_width_m;
  const int n = std::max(64, static_cast<int>(centerline.length() / 0.5));
  for (int i = 0; i < n; ++i) plot.centerline.push_back(centerline.position(centerline.length() * i / n));
  for (const auto& g : gates) {
    plot.gates.push_back({g.center - g.right * (0.5 * g.width_m), g.center + g.right * (0.5 * g.width_m), g.index});
  }
  return plot;
}

}  // namespace cfn::eval
