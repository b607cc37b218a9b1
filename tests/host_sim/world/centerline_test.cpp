// Centerline geometry (the closed centripetal Catmull-Rom spline by arc length) and the
// windowed progress projection.
#include "host_sim/world/centerline.hpp"

#include "host_sim/world/track.hpp"
#include "tests/host_sim/world/test_tracks.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <vector>

namespace {

using cfn::world::Centerline;
using cfn::world::testing::kPi;

constexpr double kCircleRadius_m = 20.0;
constexpr int kCirclePoints = 24;

std::vector<Eigen::Vector3d> circle_points() {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < kCirclePoints; ++i) {
    const double a = 2 * kPi * i / kCirclePoints;
    p.emplace_back(kCircleRadius_m * std::cos(a), kCircleRadius_m * std::sin(a), 3.0);
  }
  return p;
}

double circular_distance(double a, double b, double length) {
  const double d = std::fmod(std::abs(a - b), length);
  return std::min(d, length - d);
}

TEST(Centerline, PassesThroughEveryPathPointAtItsArcLength) {
  const auto track = cfn::world::testing::stadium_track();
  const Centerline c(track.points());
  double previous_s = -1.0;
  for (std::size_t i = 0; i < track.path.size(); ++i) {
    EXPECT_LT((c.position(c.point_s(i)) - track.path[i].pos).norm(), 1e-9) << "point " << i;
    EXPECT_GT(c.point_s(i), previous_s) << "point " << i;
    previous_s = c.point_s(i);
  }
  EXPECT_DOUBLE_EQ(c.point_s(0), 0.0);
  EXPECT_THROW(c.point_s(track.path.size()), cfn::world::TrackError);
}

// Reference: the Barry-Goldman pyramid of the centripetal Catmull-Rom segment P1 -> P2 at knot
// parameter t in [t1, t2], knots spaced by the square root of the chord (alpha = 0.5).
Eigen::Vector3d barry_goldman(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                              const Eigen::Vector3d& p2, const Eigen::Vector3d& p3, double u) {
  const double t0 = 0.0;
  const double t1 = t0 + std::pow((p1 - p0).norm(), 0.5);
  const double t2 = t1 + std::pow((p2 - p1).norm(), 0.5);
  const double t3 = t2 + std::pow((p3 - p2).norm(), 0.5);
  const double t = t1 + u * (t2 - t1);
  const auto lerp = [t](const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ta, double tb) {
    return Eigen::Vector3d(((tb - t) * a + (t - ta) * b) / (tb - ta));
  };
  const Eigen::Vector3d a1 = lerp(p0, p1, t0, t1), a2 = lerp(p1, p2, t1, t2), a3 = lerp(p2, p3, t2, t3);
  const Eigen::Vector3d b1 = lerp(a1, a2, t0, t2), b2 = lerp(a2, a3, t1, t3);
  return lerp(b1, b2, t1, t2);
}

TEST(Centerline, IsTheCentripetalCatmullRomSplineOfThePoints) {
  // Unevenly spaced points, where uniform or chordal Catmull-Rom would give another curve.
  const std::vector<Eigen::Vector3d> p{{0, 0, 2}, {1, 0, 2}, {9, 1, 3}, {10, 8, 2}, {2, 9, 4}, {-3, 4, 2}};
  const Centerline c(p);
  const std::size_t n = p.size();
  double s_hint = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    for (double u : {0.25, 0.5, 0.75}) {
      const Eigen::Vector3d ref = barry_goldman(p[(i + n - 1) % n], p[i], p[(i + 1) % n], p[(i + 2) % n], u);
      s_hint = c.project(ref, c.point_s(i), c.length());
      EXPECT_LT((c.position(s_hint) - ref).norm(), 1e-6) << "segment " << i << " u " << u;
    }
  }
}

TEST(Centerline, IsClosedAndSmoothAcrossTheEndOfTheLap) {
  const Centerline c(circle_points());
  EXPECT_LT((c.position(c.length()) - c.position(0.0)).norm(), 1e-9);
  EXPECT_LT((c.position(c.length() - 1e-6) - c.position(0.0)).norm(), 1e-5);
  EXPECT_LT((c.tangent(c.length() - 1e-6) - c.tangent(0.0)).norm(), 1e-5);
  EXPECT_LT((c.position(-5.0) - c.position(c.length() - 5.0)).norm(), 1e-9);
  EXPECT_LT((c.position(c.length() + 5.0) - c.position(5.0)).norm(), 1e-9);
}

TEST(Centerline, LengthOfACircleLikeLoopIsCloseToTwoPiR) {
  const Centerline c(circle_points());
  const double expected = 2 * kPi * kCircleRadius_m;
  EXPECT_NEAR(c.length(), expected, 1e-3 * expected);
  // The spline's turn radius stays close to the circle's too (chord-measured).
  EXPECT_NEAR(c.min_turn_radius_m(), kCircleRadius_m, 0.05 * kCircleRadius_m);
}

TEST(Centerline, StraightRunOfCollinearPointsIsExactlyStraightAndArcLengthIsMetres) {
  const Centerline c(cfn::world::testing::stadium_track().points());
  // Between x = -25 and 25 every segment and its neighbours are collinear.
  const double s0 = c.point_s(1);  // x = -25
  for (double d = 0.0; d <= 50.0; d += 1.25) {
    const Eigen::Vector3d p = c.position(s0 + d);
    EXPECT_NEAR(p.x(), -25.0 + d, 1e-6) << "d = " << d;
    EXPECT_NEAR(p.y(), 0.0, 1e-9);
    EXPECT_NEAR(p.z(), 2.0, 1e-9);
  }
}

TEST(Centerline, TangentIsUnitAndAlongTheDirectionOfTravel) {
  const Centerline c(cfn::world::testing::stadium_track().points());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> s_dist(0.0, c.length());
  for (int i = 0; i < 200; ++i) {
    const double s = s_dist(rng);
    const Eigen::Vector3d t = c.tangent(s);
    EXPECT_NEAR(t.norm(), 1.0, 1e-12);
    // Arc-length parametrisation: moving ds along s moves ds in space, along the tangent.
    const double ds = 1e-3;
    const Eigen::Vector3d fd = (c.position(s + ds) - c.position(s - ds)) / (2 * ds);
    EXPECT_NEAR(fd.norm(), 1.0, 1e-4) << "s = " << s;
    EXPECT_GT(fd.normalized().dot(t), 1.0 - 1e-6) << "s = " << s;
  }
}

TEST(Centerline, RejectsTooFewOrCoincidentPoints) {
  auto p = circle_points();
  p.resize(3);
  EXPECT_THROW(Centerline{p}, cfn::world::TrackError);
  p = circle_points();
  p[5] = p[4];
  EXPECT_THROW(Centerline{p}, cfn::world::TrackError);
}

// Brute force: the nearest of dense samples over the whole loop.
double brute_force_nearest_distance(const Centerline& c, const Eigen::Vector3d& p) {
  double best = 1e300;
  for (double s = 0.0; s < c.length(); s += 0.005) best = std::min(best, (c.position(s) - p).norm());
  return best;
}

TEST(Centerline, WindowedProjectionEqualsBruteForceNearestNearTheTrack) {
  const auto track = cfn::world::load_track(std::filesystem::path(CFN_SOURCE_DIR) /
                                            "host_sim/tracks/test/test-02-figure-eight.json");
  const Centerline c(track.points());
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> s_dist(0.0, c.length());
  std::uniform_real_distribution<double> offset(-2.0, 2.0);
  std::uniform_real_distribution<double> hint_error(-3.0, 3.0);
  for (int i = 0; i < 60; ++i) {
    const double s_true = s_dist(rng);
    const Eigen::Vector3d p = c.position(s_true) + Eigen::Vector3d(offset(rng), offset(rng), 0.5 * offset(rng));
    const double s = c.project(p, s_true + hint_error(rng));
    ASSERT_GE(s, 0.0);
    ASSERT_LT(s, c.length());
    const double brute = brute_force_nearest_distance(c, p);
    EXPECT_NEAR((c.position(s) - p).norm(), brute, 1e-4) << "sample " << i << " s_true " << s_true;
  }
}

TEST(Centerline, ProjectionWrapsAcrossTheStartInBothDirections) {
  const Centerline c(circle_points());
  const double length = c.length();
  // Just after the start, with the hint just before the end of the lap.
  const double s_a = c.project(c.position(1.0), length - 1.0);
  EXPECT_LT(circular_distance(s_a, 1.0, length), 1e-4);
  EXPECT_LT(s_a, 2.0);
  // Just before the end, with the hint just after the start.
  const double s_b = c.project(c.position(length - 1.0), 1.0);
  EXPECT_LT(circular_distance(s_b, length - 1.0, length), 1e-4);
  EXPECT_GT(s_b, length - 2.0);
  // Exactly at the start: wrapped into [0, length).
  const double s_c = c.project(c.position(0.0), length - 0.5);
  EXPECT_GE(s_c, 0.0);
  EXPECT_LT(s_c, length);
  EXPECT_LT(circular_distance(s_c, 0.0, length), 1e-4);
}

TEST(Centerline, ProjectionOnlySearchesTheWindowAroundTheHint) {
  // On the stadium the top straight is 30 m from the bottom one. A point on the bottom straight,
  // with a hint on the top straight, must map to the window (the top straight), not jump.
  const auto track = cfn::world::testing::stadium_track();
  const Centerline c(track.points());
  const double s_top = c.point_s(24);  // top straight, x = 0
  const double s = c.project(Eigen::Vector3d(0.0, 0.0, 2.0), s_top, 5.0);
  EXPECT_LE(circular_distance(s, s_top, c.length()), 5.0 + 0.5);  // + one coarse stride
  EXPECT_NEAR(c.project(Eigen::Vector3d(0.0, 0.0, 2.0), s_top, c.length()), c.point_s(6), 1e-3);
}

// The coarse walk skips samples that cannot be the nearest; evaluating them all must give the
// same s, bit for bit, for points on and far off the track, good and bad hints, any window:
// every training and test track, the figure-eight's crossing and the hairpins included.
TEST(Centerline, SkippingUnreachableSamplesGivesTheSameProjectionAsEvaluatingAll) {
  std::vector<std::filesystem::path> files;
  for (const char* dir : {"host_sim/tracks/train", "host_sim/tracks/test"})
    for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(CFN_SOURCE_DIR) / dir))
      if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 14U);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int compared = 0;
  for (const auto& f : files) {
    const Centerline c(cfn::world::load_track(f).points());
    for (int i = 0; i < 400; ++i) {
      const double s_true = unit(rng) * c.length();
      const double off = i < 300 ? 3.0 : 40.0;  // near the track, and far from it
      const Eigen::Vector3d p =
          c.position(s_true) + off * Eigen::Vector3d(unit(rng) - 0.5, unit(rng) - 0.5, 0.3 * (unit(rng) - 0.5));
      const double hint = s_true + (i % 4 == 0 ? 0.0 : (unit(rng) - 0.5) * 20.0);
      const double window = i % 5 == 0 ? c.length() : (i % 5 == 1 ? 3.0 : cfn::world::kProjectWindow_m);
      const double skipped = c.project(p, hint, window);
      const double every = c.project(p, hint, window, Centerline::CoarseWalk::EverySample);
      ASSERT_EQ(skipped, every) << f.filename() << " point " << i << " window " << window;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 400 * static_cast<int>(files.size()));
}

}  // namespace
