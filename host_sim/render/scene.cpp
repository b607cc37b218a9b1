#include "host_sim/render/scene.hpp"

#include <algorithm>
#include <cmath>

namespace cfn::render {

namespace {
constexpr double kDemoRadius_m = 60.0;      // the demo corridor curves left on this radius
constexpr double kDemoHalfWidth_m = 3.0;
constexpr double kDemoGateSpacing_m = 9.0;  // arc length between gates
constexpr double kDemoMarkerSpacing_m = 4.0;
constexpr double kDemoStart_x_m = -40.0;

// Point on the demo centreline at arc length s (starts at (kDemoStart_x_m, -20) heading +x).
Eigen::Vector3d centre_at(double s) {
  const double a = s / kDemoRadius_m;
  return {kDemoStart_x_m + kDemoRadius_m * std::sin(a), -20.0 + kDemoRadius_m * (1.0 - std::cos(a)), 0.0};
}
Eigen::Vector3d tangent_at(double s) {
  const double a = s / kDemoRadius_m;
  return {std::cos(a), std::sin(a), 0.0};
}
}  // namespace

Scene demo_scene() {
  Scene scene;
  for (int i = 0; i < 5; ++i) {
    const double s = 8.0 + kDemoGateSpacing_m * i;
    GateGeometry g;
    g.normal = tangent_at(s);
    g.up = Eigen::Vector3d::UnitZ();
    g.right = g.normal.cross(g.up);
    g.center = centre_at(s) + Eigen::Vector3d(0, 0, 2.2 + 0.3 * std::sin(1.3 * i));
    g.width_m = 2.0;
    g.height_m = 2.0;
    g.frame_thickness_m = 0.2;
    scene.gates.push_back(g);
  }
  for (double s = 0.0; s <= 60.0; s += kDemoMarkerSpacing_m) {
    const Eigen::Vector3d c = centre_at(s), t = tangent_at(s);
    const Eigen::Vector3d left(-t.y(), t.x(), 0.0);
    scene.left_markers.push_back(c + left * kDemoHalfWidth_m);
    scene.right_markers.push_back(c - left * kDemoHalfWidth_m);
  }
  return scene;
}

void fit_field_to_content(Scene& scene, double margin_m) {
  const auto include = [&](const Eigen::Vector3d& p, double reach) {
    scene.field_x_min = std::min(scene.field_x_min, p.x() - reach);
    scene.field_x_max = std::max(scene.field_x_max, p.x() + reach);
    scene.field_y_min = std::min(scene.field_y_min, p.y() - reach);
    scene.field_y_max = std::max(scene.field_y_max, p.y() + reach);
  };
  for (const auto& g : scene.gates) include(g.center, margin_m + 0.5 * std::max(g.width_m, g.height_m) + g.frame_thickness_m);
  for (const auto& m : scene.left_markers) include(m, margin_m);
  for (const auto& m : scene.right_markers) include(m, margin_m);
}

Pose demo_pose() {
  Pose p;
  p.position_m = centre_at(0.0) + Eigen::Vector3d(0, 0, 2.0);
  // A racing attitude: nose 12 degrees down (the uptilt keeps the gates in view), slightly left.
  p.attitude = Eigen::AngleAxisd(0.08, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.21, Eigen::Vector3d::UnitY());
  return p;
}

}  // namespace cfn::render
