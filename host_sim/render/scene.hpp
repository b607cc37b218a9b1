// What the onboard camera sees, as plain geometry: gates, corridor markers, the field. The lead
// fills it from the track (host_sim/eval/scene.cpp); the render code never reads track files.
// Units: metres, world frame ENU (x east, y north, z up, ground at z = 0).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace cfn::render {

// One gate: a square frame around an opening of width_m x height_m, centred on `center`.
// normal, right, up: orthonormal unit vectors (normal = direction of passage). The frame bars
// are frame_thickness_m wide and deep; two posts carry the frame down to the ground.
struct GateGeometry {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();
  Eigen::Vector3d right = -Eigen::Vector3d::UnitY();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  double width_m = 2.0;
  double height_m = 2.0;
  double frame_thickness_m = 0.2;
};

// The field is the textured ground rectangle; a stadium (advertising boards and stands) stands
// around its border. Markers are the feet (z = 0) of the corridor's boundary poles.
struct Scene {
  std::vector<GateGeometry> gates;
  std::vector<Eigen::Vector3d> left_markers;
  std::vector<Eigen::Vector3d> right_markers;
  double field_x_min = -60.0;
  double field_x_max = 60.0;
  double field_y_min = -40.0;
  double field_y_max = 40.0;
};

// Grows the field rectangle (never shrinks it) so that every gate and marker lies at least
// margin_m inside it, keeping the stadium outside the course. Call it after filling a Scene
// from a track whose extent is not known in advance.
void fit_field_to_content(Scene& scene, double margin_m = 15.0);

// A camera pose: vehicle position (world, m) and attitude (body FLU -> world).
struct Pose {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();
};

// The built-in demo scene of the contact sheet: five gates on a gentle left curve with corridor
// markers every 4 m, 3 m either side of the centreline.
Scene demo_scene();
// The pose the contact sheet is viewed from: 2 m up at the start of the demo corridor, level,
// facing along it.
Pose demo_pose();

}  // namespace cfn::render
