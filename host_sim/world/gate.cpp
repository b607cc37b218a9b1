#include "host_sim/world/gate.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

namespace cfn::world {
namespace {

// Gate-local coordinates: x along right, y along up, z along normal.
Eigen::Vector3d to_local(const Gate& g, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - g.center;
  return {d.dot(g.right), d.dot(g.up), d.dot(g.normal)};
}

// Slab test: does the segment a -> b (local coordinates) meet the box [lo, hi]?
bool segment_meets_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& lo,
                       const Eigen::Vector3d& hi) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector3d d = b - a;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (a[k] < lo[k] || a[k] > hi[k]) return false;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k], tb = (hi[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

double heading_yaw_rad(const Eigen::Vector3d& direction) {
  return std::atan2(direction.y(), direction.x());
}

std::vector<Gate> make_gates(const Track& track, const Centerline& centerline) {
  std::vector<Gate> gates;
  for (std::size_t i = 0; i < track.path.size(); ++i) {
    if (!track.path[i].gate) continue;
    Gate g;
    g.index = static_cast<int>(gates.size());
    g.path_index = static_cast<int>(i);
    g.s = centerline.point_s(i);
    g.center = track.path[i].pos;
    g.normal = centerline.tangent(g.s);
    if (std::abs(g.normal.z()) > 0.95)
      throw TrackError(track.name + ": path[" + std::to_string(i) +
                       "].gate: centerline too steep there for an upright gate (tangent z = " +
                       std::to_string(g.normal.z()) + ")");
    g.up = (Eigen::Vector3d::UnitZ() - g.normal.z() * g.normal).normalized();
    g.right = g.normal.cross(g.up);
    g.width_m = track.path[i].gate->width_m;
    g.height_m = track.path[i].gate->height_m;
    gates.push_back(g);
  }
  return gates;
}

bool segment_crosses_gate_opening(const Gate& gate, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d la = to_local(gate, a), lb = to_local(gate, b);
  if (!(la.z() < 0.0 && lb.z() >= 0.0)) return false;  // forward only, counted once
  const double t = la.z() / (la.z() - lb.z());
  const Eigen::Vector3d hit = la + t * (lb - la);
  return std::abs(hit.x()) <= 0.5 * gate.width_m && std::abs(hit.y()) <= 0.5 * gate.height_m;
}

bool segment_hits_gate_frame(const Gate& gate, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             double vehicle_radius_m) {
  const Eigen::Vector3d la = to_local(gate, a), lb = to_local(gate, b);
  const double w = 0.5 * gate.width_m, h = 0.5 * gate.height_m, t = kGateFrameThickness_m;
  const double r = std::max(0.0, vehicle_radius_m);
  const double zt = 0.5 * t + r;
  // Four bars: left and right posts span the full outer height; top and bottom span the width.
  const std::array<std::array<Eigen::Vector3d, 2>, 4> bars{{
      {Eigen::Vector3d(-w - t - r, -h - t - r, -zt), Eigen::Vector3d(-w + r, h + t + r, zt)},
      {Eigen::Vector3d(w - r, -h - t - r, -zt), Eigen::Vector3d(w + t + r, h + t + r, zt)},
      {Eigen::Vector3d(-w - t - r, h - r, -zt), Eigen::Vector3d(w + t + r, h + t + r, zt)},
      {Eigen::Vector3d(-w - t - r, -h - t - r, -zt), Eigen::Vector3d(w + t + r, -h + r, zt)},
  }};
  for (const auto& bar : bars)
    if (segment_meets_box(la, lb, bar[0], bar[1])) return true;
  // The posts, in each post's own frame (side, forward, z), origin at the foot.
  for (const GatePost& p : gate_posts(gate)) {
    const Eigen::Vector3d foot(p.foot_top.x(), p.foot_top.y(), 0.0);
    const auto local = [&](const Eigen::Vector3d& q) {
      const Eigen::Vector3d d = q - foot;
      return Eigen::Vector3d(d.dot(p.side), d.dot(p.forward), d.z());
    };
    const double hw = kGatePostHalfWidth_m + r;
    if (segment_meets_box(local(a), local(b), Eigen::Vector3d(-hw, -hw, -r),
                          Eigen::Vector3d(hw, hw, p.foot_top.z() + r)))
      return true;
  }
  return false;
}

GateReach gate_reach(const Gate& gate, double vehicle_radius_m) {
  // The corners of the boxes segment_hits_gate_frame tests, grown by the radius in their own
  // axes as it grows them (a rotated box grown that way reaches further than a sphere would).
  const double w = 0.5 * gate.width_m, h = 0.5 * gate.height_m, t = kGateFrameThickness_m;
  const double r = std::max(0.0, vehicle_radius_m);
  GateReach reach;
  reach.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  reach.hi = -reach.lo;
  const auto take = [&reach](const Eigen::Vector3d& p) {
    reach.lo = reach.lo.cwiseMin(p);
    reach.hi = reach.hi.cwiseMax(p);
  };
  // The frame: every grown bar lies in the local box |x| <= w + t + r, |y| <= h + t + r,
  // |z| <= t / 2 + r.
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2)
      for (int sz = -1; sz <= 1; sz += 2)
        take(gate.center + gate.right * (sx * (w + t + r)) + gate.up * (sy * (h + t + r)) +
             gate.normal * (sz * (0.5 * t + r)));
  // The posts: kGatePostHalfWidth_m + r about their axis, from -r to r above the frame's bottom.
  const double hw = kGatePostHalfWidth_m + r;
  for (const GatePost& p : gate_posts(gate)) {
    const Eigen::Vector3d foot(p.foot_top.x(), p.foot_top.y(), 0.0);
    for (int ss = -1; ss <= 1; ss += 2)
      for (int sf = -1; sf <= 1; sf += 2)
        for (const double z : {-r, p.foot_top.z() + r})
          take(foot + p.side * (ss * hw) + p.forward * (sf * hw) + Eigen::Vector3d(0.0, 0.0, z));
  }
  reach.lo.array() -= 1e-6;  // against rounding: the exact test works in other axes
  reach.hi.array() += 1e-6;
  return reach;
}

std::vector<GatePost> gate_posts(const Gate& g) {
  std::vector<GatePost> posts;
  const double t = kGateFrameThickness_m, hw = 0.5 * g.width_m, hh = 0.5 * g.height_m;
  Eigen::Vector3d forward = g.normal;
  forward.z() = 0.0;
  if (forward.norm() < 1e-6) return posts;  // a gate lying flat has no posts
  forward.normalize();
  const Eigen::Vector3d side = Eigen::Vector3d::UnitZ().cross(forward);
  for (int s = -1; s <= 1; s += 2) {
    const Eigen::Vector3d foot_top = g.center + g.right * (s * (hw + 0.5 * t)) - g.up * (hh + t);
    if (foot_top.z() <= 0.05) continue;
    posts.push_back({foot_top, forward, side});
  }
  return posts;
}

}  // namespace cfn::world
