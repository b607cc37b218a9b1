// Centerline geometry (the closed centripetal Catmull-Rom spline by arc length) and the
// windowed progress projection.
#include "host_sim/world/centerline.hpp"

#include "host_sim/world/track.hpp"
#include "tests/host_sim/world/test_tracks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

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
  EXPECT_LE(circular_distance(s, s_top, c.length()), 5.0 + 0.1);
  EXPECT_NEAR(c.project(Eigen::Vector3d(0.0, 0.0, 2.0), s_top, c.length()), c.point_s(6), 1e-3);
}

}  // namespace
