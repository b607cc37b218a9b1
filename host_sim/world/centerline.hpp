// The track's centerline: the closed centripetal Catmull-Rom spline (alpha = 0.5) through the
// path points, parametrised by arc length s in metres, s in [0, length()). s = 0 is path[0].
//
// Arc length is tabulated densely (kSamplesPerSegment samples per spline segment, each interval
// integrated by 3-point Gauss-Legendre) and inverted by binary search for the interval, then
// Newton steps on the arc length inside it; position(s), point_s() and project() use the same
// table, so they agree with each other to rounding.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <vector>

namespace cfn::world {

inline constexpr int kSamplesPerSegment = 256;
// project() searches this far either side of the hint by default: far more than a racing quad
// flies between two referee steps (30 m/s * 0.02 s), far less than any track's length.
inline constexpr double kProjectWindow_m = 10.0;
// project() compares every kProjectStride-th table sample, then refines between the neighbours.
inline constexpr int kProjectStride = 16;

class Centerline {
 public:
  // Throws TrackError if there are fewer than 4 points or two consecutive points coincide.
  explicit Centerline(const std::vector<Eigen::Vector3d>& points);

  double length() const { return length_; }                 // m, one lap
  double wrap(double s) const;                              // into [0, length)
  Eigen::Vector3d position(double s) const;                 // world, m; s is wrapped
  Eigen::Vector3d tangent(double s) const;                  // unit, direction of travel
  double curvature(double s) const;                         // 1/m, 3-D curvature
  double point_s(std::size_t path_index) const;             // s of path point i
  std::size_t point_count() const { return points_.size(); }

  // Arc length of the centerline point nearest to p among those within `window_m` of s_hint
  // (measured along the track, wrapping across s = 0; the window's edge is honoured to within
  // one coarse stride, kProjectStride table samples). Cost grows with the window, not with the
  // track. Returns s in [0, length). The coarse walk skips samples that provably cannot be
  // the nearest; EverySample evaluates them all and gives the same answer, bit for bit (for
  // the test that shows it, and benchmarks).
  enum class CoarseWalk { SkipUnreachable, EverySample };
  double project(const Eigen::Vector3d& p, double s_hint, double window_m = kProjectWindow_m,
                 CoarseWalk walk = CoarseWalk::SkipUnreachable) const;
  // The table sample project() starts its walk from. project() reads s_hint only through it,
  // so two hints with the same anchor give the same answer for a point, bit for bit (the
  // referee reuses a projection on that ground).
  std::size_t project_anchor(double s_hint) const { return sample_of_s(wrap(s_hint)); }

  // The tightest turn on the loop (m): the smallest radius of the circle through
  // position(s - half_chord_m), position(s), position(s + half_chord_m), s every 0.25 m. A
  // chord, not the pointwise curvature(), because the spline is only C1: its curvature jumps at
  // the path points, and a vehicle feels the turn over metres, not at a point.
  double min_turn_radius_m(double half_chord_m = 2.0) const;

 private:
  struct Segment {  // p(u) = ((a u + b) u + c) u + d, u in [0, 1]
    Eigen::Vector3d a, b, c, d;
  };
  // g = segment index + u, in [0, n). Inline: project()'s golden-section search is a chain of
  // 50 of these, and a call each was a fifth of its time.
  Eigen::Vector3d eval(double g) const {
    const std::size_t i = std::min(static_cast<std::size_t>(g), segments_.size() - 1);
    const double u = g - static_cast<double>(i);
    const Segment& s = segments_[i];
    return ((s.a * u + s.b) * u + s.c) * u + s.d;
  }
  Eigen::Vector3d eval_d1(double g) const;     // dp/dg
  Eigen::Vector3d eval_d2(double g) const;     // d2p/dg2
  double wrap_g(double g) const;
  double g_of_s(double s) const;               // s already wrapped
  double s_of_g(double g) const;               // g already wrapped
  std::size_t sample_of_s(double s) const;     // table index k with s_k <= s < s_{k+1}
  double arc_in_interval(std::size_t k, double g) const;  // arc length from g_k to g

  std::vector<Eigen::Vector3d> points_;
  std::vector<Segment> segments_;
  std::vector<double> s_table_;  // s at g = k / kSamplesPerSegment, k = 0 .. n*M (last = length)
  double length_ = 0.0;
  double max_stride_arc_ = 0.0;  // the longest arc between table samples kProjectStride apart
};

}  // namespace cfn::world
