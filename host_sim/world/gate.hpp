// Gates: a rectangular opening centred on a path point, its plane normal to the centerline.
//
// Gate frame (FLU-like, so a vehicle flying through faces along `normal`):
//   normal = centerline tangent at the gate (direction of travel, "forward"),
//   up     = world +z made orthogonal to normal (Gram-Schmidt), unit,
//   right  = normal x up (so right, up, normal is a right-handed set and left = -right).
// The opening spans |right offset| <= width_m/2 and |up offset| <= height_m/2. Around it sits a
// square tube of side kGateFrameThickness_m: it fills the band between the opening and the
// opening grown by that thickness on every side, and is that thick along the normal.
#pragma once

#include "host_sim/world/centerline.hpp"
#include "host_sim/world/track.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products on the gate axes

#include <vector>

namespace cfn::world {

inline constexpr double kGateFrameThickness_m = 0.1;

struct Gate {
  int index = 0;       // 0 .. gates per lap - 1, in path order
  int path_index = 0;  // the path point it is centred on
  double s = 0.0;      // arc length of its centre along the centerline, m
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  // unit, direction of travel
  Eigen::Vector3d right = -Eigen::Vector3d::UnitY();  // unit
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();      // unit
  double width_m = 0.0;
  double height_m = 0.0;
};

// The gates of a track in path order. Throws TrackError naming the gate if the centerline is
// too steep there (|tangent.z| > 0.95) for the gate to have a defined up direction.
std::vector<Gate> make_gates(const Track& track, const Centerline& centerline);

// True if the straight move a -> b crosses the gate plane from behind to in front (along
// `normal`) and the crossing point lies inside the opening (edges included). A move that ends
// exactly on the plane counts; the next move, starting on the plane, does not count again.
bool segment_crosses_gate_opening(const Gate& gate, const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// The posts that hold a gate up, as the camera draws them (host_sim/render/camera.cpp,
// gate_boxes): one under each bottom corner of the frame, from the ground to the frame's bottom
// edge, a vertical square bar kGatePostHalfWidth_m * 2 wide, faces along the gate's horizontal
// normal. None when the frame's bottom is within 5 cm of the ground or the gate lies flat.
inline constexpr double kGatePostHalfWidth_m = 0.3 * kGateFrameThickness_m;
struct GatePost {
  Eigen::Vector3d foot_top;  // top of the post (its foot is straight below, at z = 0)
  Eigen::Vector3d forward;   // horizontal unit normal of the gate
  Eigen::Vector3d side;      // z x forward
};
std::vector<GatePost> gate_posts(const Gate& gate);

// True if a sphere of radius vehicle_radius_m swept along a -> b touches the gate frame or its
// posts (each bar and post as a box grown by the radius: slightly conservative at the corners).
bool segment_hits_gate_frame(const Gate& gate, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             double vehicle_radius_m);

// An axis-aligned world box outside which segment_hits_gate_frame finds nothing: the boxes of
// the frame's bars and of the posts grown by the vehicle's radius, and 1 µm more against
// rounding. A move whose own bounding box misses it cannot hit the gate, so a race asks this
// first: at any step nearly every gate is far away, and the exact test is the costly one.
struct GateReach {
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  bool may_meet(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    return (a.cwiseMin(b).array() <= hi.array()).all() && (a.cwiseMax(b).array() >= lo.array()).all();
  }
};
GateReach gate_reach(const Gate& gate, double vehicle_radius_m);

// Yaw (rad, about world +z, 0 = facing +x east, CCW positive) of a direction's horizontal part.
double heading_yaw_rad(const Eigen::Vector3d& direction);

}  // namespace cfn::world
