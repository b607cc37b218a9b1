// Ground-truth waypoints: 5 centerline points ahead of the progress point, in the body frame.
#include "host_sim/world/waypoints.hpp"

#include "tests/host_sim/world/test_tracks.hpp"

#include <gtest/gtest.h>

namespace {

using cfn::world::kWaypointCount;
using cfn::world::kWaypointSpacing_m;
using Eigen::Quaterniond;
using Eigen::Vector3d;

class WaypointsTest : public ::testing::Test {
 protected:
  cfn::world::Track track = cfn::world::testing::stadium_track();
  cfn::world::Centerline centerline{track.points()};
  // x = -10 on the eastward bottom straight: all 5 waypoints (up to 12.5 m ahead) stay on it.
  double s_straight = centerline.point_s(4);
};

TEST_F(WaypointsTest, FacingAlongAStraightTheyLieAheadOnTheBodyXAxis) {
  static_assert(kWaypointCount == 5);
  const auto wp = cfn::world::ground_truth_waypoints(centerline, s_straight,
                                                     centerline.position(s_straight),
                                                     Quaterniond::Identity());
  for (std::size_t i = 0; i < kWaypointCount; ++i) {
    EXPECT_NEAR(wp[i].x(), kWaypointSpacing_m * (i + 1), 1e-6) << "waypoint " << i;
    EXPECT_NEAR(wp[i].y(), 0.0, 1e-9) << "waypoint " << i;
    EXPECT_NEAR(wp[i].z(), 0.0, 1e-9) << "waypoint " << i;
  }
}

TEST_F(WaypointsTest, YawingTheVehicleLeftRotatesThemToItsRight) {
  // Facing north (yaw +90 deg): the track ahead (east) is on the body's right, -y in FLU.
  const Quaterniond yaw_left(Eigen::AngleAxisd(cfn::world::testing::kPi / 2, Vector3d::UnitZ()));
  const auto wp = cfn::world::ground_truth_waypoints(centerline, s_straight,
                                                     centerline.position(s_straight), yaw_left);
  for (std::size_t i = 0; i < kWaypointCount; ++i) {
    EXPECT_NEAR(wp[i].x(), 0.0, 1e-6) << "waypoint " << i;
    EXPECT_NEAR(wp[i].y(), -kWaypointSpacing_m * (i + 1), 1e-6) << "waypoint " << i;
    EXPECT_NEAR(wp[i].z(), 0.0, 1e-9) << "waypoint " << i;
  }
}

TEST_F(WaypointsTest, AreRelativeToTheVehiclePositionNotToTheProgressPoint) {
  const Vector3d above_and_left = centerline.position(s_straight) + Vector3d(0.0, 1.0, 1.5);
  const auto wp = cfn::world::ground_truth_waypoints(centerline, s_straight, above_and_left,
                                                     Quaterniond::Identity());
  for (std::size_t i = 0; i < kWaypointCount; ++i) {
    EXPECT_NEAR(wp[i].y(), -1.0, 1e-9);
    EXPECT_NEAR(wp[i].z(), -1.5, 1e-9);
  }
}

TEST_F(WaypointsTest, WrapAcrossTheEndOfTheLap) {
  const double s = centerline.length() - 1.0;
  const Vector3d pos = centerline.position(s);
  const auto wp = cfn::world::ground_truth_waypoints(centerline, s, pos, Quaterniond::Identity());
  for (std::size_t i = 0; i < kWaypointCount; ++i) {
    const double s_i = kWaypointSpacing_m * (i + 1) - 1.0;  // past the start
    EXPECT_LT((wp[i] - (centerline.position(s_i) - pos)).norm(), 1e-9) << "waypoint " << i;
  }
}

TEST_F(WaypointsTest, AreSpacedUniformlyInArcLengthInATurn) {
  const double s_turn = centerline.point_s(14);  // in the east semicircle
  const auto wp = cfn::world::ground_truth_waypoints(centerline, s_turn, centerline.position(s_turn),
                                                     Quaterniond::Identity());
  for (std::size_t i = 0; i < kWaypointCount; ++i) {
    const Vector3d expected = centerline.position(s_turn + kWaypointSpacing_m * (i + 1)) -
                              centerline.position(s_turn);
    EXPECT_LT((wp[i] - expected).norm(), 1e-9);
    if (i > 0) {
      const double chord = (wp[i] - wp[i - 1]).norm();
      EXPECT_LT(chord, kWaypointSpacing_m + 1e-9);        // a chord is shorter than its arc
      EXPECT_GT(chord, 0.99 * kWaypointSpacing_m);        // at a radius of 15 m, barely
    }
  }
}

}  // namespace
