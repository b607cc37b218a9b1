#include "host_sim/world/centerline.hpp"

#include "host_sim/world/track.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace cfn::world {
namespace {

// Centripetal knot interval: the square root of the chord length (alpha = 0.5).
double knot_interval(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::sqrt((b - a).norm());
}

}  // namespace

Centerline::Centerline(const std::vector<Eigen::Vector3d>& points) : points_(points) {
  const std::size_t n = points_.size();
  if (n < kMinPathPoints)
    throw TrackError("centerline: needs at least " + std::to_string(kMinPathPoints) +
                     " points, got " + std::to_string(n));
  for (std::size_t i = 0; i < n; ++i)
    if ((points_[(i + 1) % n] - points_[i]).norm() < 1e-9)
      throw TrackError("centerline: points " + std::to_string(i) + " and " +
                       std::to_string((i + 1) % n) + " coincide");

  // Each segment P1 -> P2 as a cubic Hermite curve whose end tangents are those of the
  // centripetal Catmull-Rom spline (Barry-Goldman pyramid differentiated at the knots).
  segments_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p0 = points_[(i + n - 1) % n];
    const Eigen::Vector3d& p1 = points_[i];
    const Eigen::Vector3d& p2 = points_[(i + 1) % n];
    const Eigen::Vector3d& p3 = points_[(i + 2) % n];
    const double dt0 = knot_interval(p0, p1), dt1 = knot_interval(p1, p2),
                 dt2 = knot_interval(p2, p3);
    Eigen::Vector3d m1 = (p1 - p0) / dt0 - (p2 - p0) / (dt0 + dt1) + (p2 - p1) / dt1;
    Eigen::Vector3d m2 = (p2 - p1) / dt1 - (p3 - p1) / (dt1 + dt2) + (p3 - p2) / dt2;
    m1 *= dt1;  // from d/dt to d/du, u = (t - t1) / dt1
    m2 *= dt1;
    Segment seg;
    seg.a = 2.0 * p1 - 2.0 * p2 + m1 + m2;
    seg.b = -3.0 * p1 + 3.0 * p2 - 2.0 * m1 - m2;
    seg.c = m1;
    seg.d = p1;
    segments_.push_back(seg);
  }

  // Arc-length table; 3-point Gauss-Legendre per interval is exact to ~1e-9 m at this density.
  const std::size_t samples = n * kSamplesPerSegment;
  s_table_.resize(samples + 1);
  s_table_[0] = 0.0;
  for (std::size_t k = 0; k < samples; ++k)
    s_table_[k + 1] =
        s_table_[k] + arc_in_interval(k, static_cast<double>(k + 1) / kSamplesPerSegment);
  length_ = s_table_.back();
  for (std::size_t k = 0; k < samples; ++k) {
    const std::size_t k2 = (k + kProjectStride) % samples;
    const double arc = k2 > k ? s_table_[k2] - s_table_[k] : s_table_[k2] + length_ - s_table_[k];
    max_stride_arc_ = std::max(max_stride_arc_, arc);
  }
}

double Centerline::wrap(double s) const {
  double w = std::fmod(s, length_);
  if (w < 0.0) w += length_;
  if (w >= length_) w = 0.0;  // fmod of a tiny negative can round up to length_
  return w;
}

double Centerline::wrap_g(double g) const {
  const double n = static_cast<double>(segments_.size());
  if (g >= 0.0 && g < n) return g;  // what fmod gives (it is exact), without its cost
  double w = std::fmod(g, n);
  if (w < 0.0) w += n;
  if (w >= n) w = 0.0;
  return w;
}

Eigen::Vector3d Centerline::eval_d1(double g) const {
  const std::size_t i = std::min(static_cast<std::size_t>(g), segments_.size() - 1);
  const double u = g - static_cast<double>(i);
  const Segment& s = segments_[i];
  return (3.0 * s.a * u + 2.0 * s.b) * u + s.c;
}

Eigen::Vector3d Centerline::eval_d2(double g) const {
  const std::size_t i = std::min(static_cast<std::size_t>(g), segments_.size() - 1);
  const double u = g - static_cast<double>(i);
  const Segment& s = segments_[i];
  return 6.0 * s.a * u + 2.0 * s.b;
}

std::size_t Centerline::sample_of_s(double s) const {
  const auto it = std::upper_bound(s_table_.begin(), s_table_.end(), s);
  const std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - s_table_.begin() - 1, 0));
  return std::min(k, s_table_.size() - 2);
}

double Centerline::arc_in_interval(std::size_t k, double g) const {
  const double g0 = static_cast<double>(k) / kSamplesPerSegment;
  const double half = 0.5 * (g - g0), mid = g0 + half;
  const double x = std::sqrt(3.0 / 5.0) * half;
  return half * (5.0 / 9.0 * eval_d1(mid - x).norm() + 8.0 / 9.0 * eval_d1(mid).norm() +
                 5.0 / 9.0 * eval_d1(mid + x).norm());
}

double Centerline::g_of_s(double s) const {
  const std::size_t k = sample_of_s(s);
  const double span = s_table_[k + 1] - s_table_[k];
  const double frac = span > 0.0 ? (s - s_table_[k]) / span : 0.0;
  const double g_lo = static_cast<double>(k) / kSamplesPerSegment;
  const double g_hi = static_cast<double>(k + 1) / kSamplesPerSegment;
  double g = g_lo + frac * (g_hi - g_lo);
  // The speed |dp/dg| varies inside an interval; two Newton steps take the linear guess to
  // rounding error.
  for (int it = 0; it < 2; ++it) {
    const double speed = eval_d1(g).norm();
    if (!(speed > 0.0)) break;
    g = std::clamp(g - (s_table_[k] + arc_in_interval(k, g) - s) / speed, g_lo, g_hi);
  }
  return g;
}

double Centerline::s_of_g(double g) const {
  const double x = g * kSamplesPerSegment;
  const std::size_t k = std::min(static_cast<std::size_t>(x), s_table_.size() - 2);
  return s_table_[k] + arc_in_interval(k, g);
}

Eigen::Vector3d Centerline::position(double s) const { return eval(g_of_s(wrap(s))); }

Eigen::Vector3d Centerline::tangent(double s) const {
  return eval_d1(g_of_s(wrap(s))).normalized();
}

double Centerline::curvature(double s) const {
  const double g = g_of_s(wrap(s));
  const Eigen::Vector3d d1 = eval_d1(g);
  return d1.cross(eval_d2(g)).norm() / std::pow(d1.norm(), 3);
}

double Centerline::point_s(std::size_t path_index) const {
  if (path_index >= points_.size())
    throw TrackError("centerline: path index " + std::to_string(path_index) + " out of range (" +
                     std::to_string(points_.size()) + " points)");
  return s_table_[path_index * kSamplesPerSegment];
}

namespace {
// What the skipping in project() allows for the arc table's error (about 1e-9 m per table
// interval) and rounding: far more than both, far less than a coarse stride (about 0.2 m).
constexpr double kProjectSkipMargin_m = 1e-4;
}  // namespace

double Centerline::project(const Eigen::Vector3d& p, double s_hint, double window_m, CoarseWalk walk) const {
  const std::ptrdiff_t samples = static_cast<std::ptrdiff_t>(s_table_.size() - 1);
  const auto sample_point = [this](std::ptrdiff_t k) {
    return eval(static_cast<double>(k) / kSamplesPerSegment);
  };
  const double window = std::min(window_m, 0.5 * length_);
  const std::ptrdiff_t k0 = static_cast<std::ptrdiff_t>(project_anchor(s_hint));

  // Coarse: the nearest of every kProjectStride-th table sample in the window, walking both
  // ways from the hint (about 0.2 m apart on our tracks, far below any turn radius, so the
  // nearest coarse sample brackets the true nearest point). The walk keeps the sample index
  // unwrapped (the fine search below works across s = 0 with it) and wrapped, stepping the
  // wrapped one by a conditional add: integer division per step cost as much as the spline.
  //
  // A sample need not be evaluated when it cannot be nearer than the best so far: samples an
  // arc A beyond one at distance d are at least d - A from p (a chord is never longer than its
  // arc), so after a sample at d every one within d - best (less a margin for the arc table's
  // error) along the walk is skipped. The walk, its window and the sample it keeps are the same
  // as evaluating them all (docs/performance.md).
  const double length = length_;
  std::ptrdiff_t best_k = k0;
  double best_d2 = (sample_point(k0) - p).squaredNorm();
  for (int dir = -1; dir <= 1; dir += 2) {
    double walked = 0.0;
    double skip_below = -1.0;  // walked arc up to which no sample can beat the best
    std::ptrdiff_t k = k0, k_wrapped = k0;  // k0 is in [0, samples)
    double s_k = s_table_[static_cast<std::size_t>(k0)];
    for (std::ptrdiff_t step = 0; step * kProjectStride < samples && walked <= window; ++step) {
      k += dir * kProjectStride;
      k_wrapped += dir * kProjectStride;  // kProjectStride < samples: one correction at most
      if (k_wrapped < 0) k_wrapped += samples;
      else if (k_wrapped >= samples) k_wrapped -= samples;
      const double s_next = s_table_[static_cast<std::size_t>(k_wrapped)];
      double arc = s_next - s_k;
      if (dir > 0 && arc < 0.0) arc += length;
      if (dir < 0 && arc > 0.0) arc -= length;
      walked += std::abs(arc);
      s_k = s_next;
      if (walked < skip_below && walk == CoarseWalk::SkipUnreachable) continue;
      const double d2 = (sample_point(k_wrapped) - p).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best_k = k;
      }
      skip_below = walked + (std::sqrt(d2) - std::sqrt(best_d2)) * (1.0 - 1e-6) - kProjectSkipMargin_m;
      // Every sample the walk has left is at most one stride's arc past the window, so once
      // skip_below is beyond that the rest would all be skipped: stop (the same walk, shorter).
      if (walk == CoarseWalk::SkipUnreachable && skip_below > window + max_stride_arc_ + kProjectSkipMargin_m) break;
    }
  }

  // Fine: golden-section search on the two intervals around that sample.
  const double inv_phi = (std::sqrt(5.0) - 1.0) / 2.0;
  const auto dist2 = [&](double x) {
    return (eval(wrap_g(x / kSamplesPerSegment)) - p).squaredNorm();
  };
  double lo = static_cast<double>(best_k - kProjectStride), hi = static_cast<double>(best_k + kProjectStride);
  double x1 = hi - inv_phi * (hi - lo), x2 = lo + inv_phi * (hi - lo);
  double f1 = dist2(x1), f2 = dist2(x2);
  for (int it = 0; it < 48; ++it) {  // shrinks the bracket by 0.618^48 ~ 1e-10
    if (f1 < f2) {
      hi = x2; x2 = x1; f2 = f1;
      x1 = hi - inv_phi * (hi - lo); f1 = dist2(x1);
    } else {
      lo = x1; x1 = x2; f1 = f2;
      x2 = lo + inv_phi * (hi - lo); f2 = dist2(x2);
    }
  }
  return wrap(s_of_g(wrap_g(0.5 * (lo + hi) / kSamplesPerSegment)));
}

double Centerline::min_turn_radius_m(double half_chord_m) const {
  double r_min = std::numeric_limits<double>::infinity();
  const int steps = static_cast<int>(std::ceil(length_ / 0.25));
  for (int k = 0; k < steps; ++k) {
    const double s = length_ * k / steps;
    const Eigen::Vector3d a = position(s - half_chord_m), b = position(s), c = position(s + half_chord_m);
    const double area2 = (b - a).cross(c - a).norm();  // twice the triangle's area
    if (area2 < 1e-12) continue;                        // straight: infinite radius
    r_min = std::min(r_min, (b - a).norm() * (c - b).norm() * (a - c).norm() / (2.0 * area2));
  }
  return r_min;
}

}  // namespace cfn::world
