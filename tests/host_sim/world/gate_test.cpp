// Gates: their frame axes, the forward crossing of the opening, and the frame collision test.
#include "host_sim/world/gate.hpp"

#include "tests/host_sim/world/test_tracks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace {

using cfn::world::Gate;
using Eigen::Vector3d;

class GateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    gates = cfn::world::make_gates(track, centerline);
    ASSERT_EQ(gates.size(), 3u);
    gate = gates[0];  // at (0, 0, 2) on the eastward bottom straight, 2 m x 2 m
  }
  cfn::world::Track track = cfn::world::testing::stadium_track();
  cfn::world::Centerline centerline{track.points()};
  std::vector<Gate> gates;
  Gate gate;
};

TEST_F(GateTest, GatesAreInPathOrderWithTheirFrameAxes) {
  EXPECT_EQ(gates[0].path_index, 6);
  EXPECT_EQ(gates[1].path_index, 10);
  EXPECT_EQ(gates[2].path_index, 24);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(gates[i].index, i);
  EXPECT_NEAR(gate.s, centerline.point_s(6), 1e-12);
  EXPECT_LT((gate.center - Vector3d(0, 0, 2)).norm(), 1e-12);
  EXPECT_LT((gate.normal - Vector3d(1, 0, 0)).norm(), 1e-9);   // direction of travel: east
  EXPECT_LT((gate.up - Vector3d(0, 0, 1)).norm(), 1e-9);
  EXPECT_LT((gate.right - Vector3d(0, -1, 0)).norm(), 1e-9);   // normal x up: south
  EXPECT_LT((gates[2].normal - Vector3d(-1, 0, 0)).norm(), 1e-9);  // top straight: west
  EXPECT_LT((gates[2].right - Vector3d(0, 1, 0)).norm(), 1e-9);
  EXPECT_NEAR(cfn::world::heading_yaw_rad(gates[2].normal), cfn::world::testing::kPi, 1e-9);
}

TEST_F(GateTest, UpIsWorldZMadeOrthogonalToAClimbingNormal) {
  for (auto& p : track.path) p.pos.z() += 0.2 * p.pos.x();  // climb eastwards on the straight
  for (auto& p : track.path) p.pos.z() = std::max(p.pos.z(), 0.5);
  const cfn::world::Centerline climbing(track.points());
  const Gate g = cfn::world::make_gates(track, climbing)[0];
  EXPECT_NEAR(g.normal.dot(g.up), 0.0, 1e-12);
  EXPECT_NEAR(g.up.norm(), 1.0, 1e-12);
  EXPECT_GT(g.up.z(), 0.9);
  EXPECT_LT(g.up.x(), 0.0);  // leans back against the climb
  EXPECT_LT((g.right - g.normal.cross(g.up)).norm(), 1e-12);
}

TEST_F(GateTest, ASteepGateIsRejectedByName) {
  // A tower: the centerline rises straight up through the gate's point.
  track.path[5].pos = Vector3d(0.0, 0.0, 10.0);
  track.path[6].pos = Vector3d(0.0, 0.0, 20.0);
  track.path[7].pos = Vector3d(0.1, 0.0, 30.0);
  const cfn::world::Centerline steep(track.points());
  try {
    cfn::world::make_gates(track, steep);
    ADD_FAILURE() << "a vertical gate was accepted";
  } catch (const cfn::world::TrackError& e) {
    EXPECT_NE(std::string(e.what()).find("path[6].gate"), std::string::npos) << e.what();
  }
}

TEST_F(GateTest, MoveThroughTheOpeningForwardsCounts) {
  EXPECT_TRUE(segment_crosses_gate_opening(gate, Vector3d(-0.5, 0.3, 2.2), Vector3d(0.5, 0.3, 2.2)));
  EXPECT_TRUE(segment_crosses_gate_opening(gate, Vector3d(-0.5, 0.9, 1.1), Vector3d(0.5, 0.9, 1.1)));
  // The crossing point matters, not the end points: a diagonal move entering the opening.
  EXPECT_TRUE(segment_crosses_gate_opening(gate, Vector3d(-1.0, 1.5, 2.0), Vector3d(1.0, -0.5, 2.0)));
}

TEST_F(GateTest, MoveBackwardsThroughTheOpeningDoesNotCount) {
  EXPECT_FALSE(segment_crosses_gate_opening(gate, Vector3d(0.5, 0.3, 2.2), Vector3d(-0.5, 0.3, 2.2)));
}

TEST_F(GateTest, MoveOutsideTheOpeningDoesNotCount) {
  EXPECT_FALSE(segment_crosses_gate_opening(gate, Vector3d(-0.5, 1.05, 2.0), Vector3d(0.5, 1.05, 2.0)));
  EXPECT_FALSE(segment_crosses_gate_opening(gate, Vector3d(-0.5, 0.0, 3.05), Vector3d(0.5, 0.0, 3.05)));
  EXPECT_FALSE(segment_crosses_gate_opening(gate, Vector3d(-0.5, 0.0, 0.9), Vector3d(0.5, 0.0, 0.9)));
  EXPECT_FALSE(segment_crosses_gate_opening(gate, Vector3d(-0.5, 5.0, 2.0), Vector3d(0.5, 5.0, 2.0)));
}

TEST_F(GateTest, MovesThatDoNotReachThePlaneDoNotCount) {
  EXPECT_FALSE(segment_crosses_gate_opening(gate, Vector3d(-1.0, 0, 2), Vector3d(-0.1, 0, 2)));
  EXPECT_FALSE(segment_crosses_gate_opening(gate, Vector3d(0.1, 0, 2), Vector3d(1.0, 0, 2)));
}

TEST_F(GateTest, ACrossingSplitOverStepsCountsOnce) {
  // Ending exactly on the plane, then leaving it: one crossing.
  const Vector3d a(-0.01, 0.0, 2.0), on(0.0, 0.0, 2.0), b(0.01, 0.0, 2.0);
  EXPECT_EQ(int(segment_crosses_gate_opening(gate, a, on)) + int(segment_crosses_gate_opening(gate, on, b)), 1);
  // A fly-through in 1 mm steps: exactly one step counts.
  int crossings = 0;
  for (int k = -1000; k < 1000; ++k)
    crossings += segment_crosses_gate_opening(gate, Vector3d(k * 1e-3, 0.2, 2.1),
                                              Vector3d((k + 1) * 1e-3, 0.2, 2.1));
  EXPECT_EQ(crossings, 1);
}

TEST_F(GateTest, FlyingThroughTheFrameHitsItAndDoesNotCount) {
  // The right post occupies 1.0 .. 1.1 m to the right (y -1.0 .. -1.1), 0.1 m deep.
  const Vector3d a(-0.5, -1.05, 2.0), b(0.5, -1.05, 2.0);
  EXPECT_TRUE(segment_hits_gate_frame(gate, a, b, 0.0));
  EXPECT_FALSE(segment_crosses_gate_opening(gate, a, b));
  // The top bar, from above the opening.
  EXPECT_TRUE(segment_hits_gate_frame(gate, Vector3d(-0.5, 0.0, 3.05), Vector3d(0.5, 0.0, 3.05), 0.0));
}

TEST_F(GateTest, TheOpeningIsClearButTheVehicleRadiusCounts) {
  EXPECT_FALSE(segment_hits_gate_frame(gate, Vector3d(-0.5, 0, 2), Vector3d(0.5, 0, 2), 0.2));
  // 0.95 m off centre with a 0.1 m radius reaches the post's inner face at 1.0 m.
  const Vector3d a(-0.5, 0.95, 2.0), b(0.5, 0.95, 2.0);
  EXPECT_FALSE(segment_hits_gate_frame(gate, a, b, 0.0));
  EXPECT_TRUE(segment_hits_gate_frame(gate, a, b, 0.1));
  EXPECT_TRUE(segment_crosses_gate_opening(gate, a, b));
}

TEST_F(GateTest, ThePostsUnderTheFrameCollideAsDrawn) {
  // Gate 0: centre (0, 0, 2), 2 m x 2 m, frame 0.1 m: the posts stand under the bottom corners
  // at 1.05 m either side (y = -1.05 right, +1.05 left), from the ground to z = 0.9 m.
  const std::vector<cfn::world::GatePost> posts = cfn::world::gate_posts(gate);
  ASSERT_EQ(posts.size(), 2u);
  EXPECT_NEAR(posts[0].foot_top.z(), 0.9, 1e-9);
  EXPECT_NEAR(std::abs(posts[0].foot_top.y()), 1.05, 1e-9);
  // Flying through a post at half its height (x -0.5 -> 0.5 at y = -1.05, z = 0.5) crashes.
  EXPECT_TRUE(segment_hits_gate_frame(gate, Vector3d(-0.5, -1.05, 0.5), Vector3d(0.5, -1.05, 0.5), 0.0));
  EXPECT_TRUE(segment_hits_gate_frame(gate, Vector3d(-0.5, 1.05, 0.3), Vector3d(0.5, 1.05, 0.3), 0.0));
  // Between the posts, under the gate, is clear; so is beside a post by more than the radius.
  EXPECT_FALSE(segment_hits_gate_frame(gate, Vector3d(-0.5, 0.0, 0.5), Vector3d(0.5, 0.0, 0.5), 0.1));
  EXPECT_FALSE(segment_hits_gate_frame(gate, Vector3d(-0.5, -1.3, 0.5), Vector3d(0.5, -1.3, 0.5), 0.1));
}

TEST_F(GateTest, PassingBesideOrInFrontOfTheFrameDoesNotHitIt) {
  EXPECT_FALSE(segment_hits_gate_frame(gate, Vector3d(-0.5, 1.3, 2), Vector3d(0.5, 1.3, 2), 0.1));
  EXPECT_FALSE(segment_hits_gate_frame(gate, Vector3d(-1.0, -1.05, 2), Vector3d(-0.2, -1.05, 2), 0.1));
  EXPECT_FALSE(segment_hits_gate_frame(gate, Vector3d(-0.5, 0, 3.3), Vector3d(0.5, 0, 3.3), 0.1));
}

// The race skips the exact collision test for a gate whose reach box the move misses: that box
// must hold every move that hits (frame and posts, any radius), and leave out far ones. Random
// moves around the stadium's gates and a climbing, yawed gate with tall posts.
TEST_F(GateTest, EveryMoveThatHitsAGateMeetsItsReachBox) {
  std::vector<Gate> all = gates;
  Gate tilted;
  tilted.center = Vector3d(5.0, -3.0, 3.5);
  tilted.normal = Vector3d(std::cos(0.6) * std::cos(0.35), std::sin(0.6) * std::cos(0.35), std::sin(0.35));
  tilted.up = (Vector3d::UnitZ() - tilted.normal.z() * tilted.normal).normalized();
  tilted.right = tilted.normal.cross(tilted.up);
  tilted.width_m = 1.5;
  tilted.height_m = 1.2;
  all.push_back(tilted);
  std::uint64_t x = 12345;
  const auto uniform = [&x](double lo, double hi) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * static_cast<double>(x >> 11) / 9007199254740992.0;
  };
  int hits = 0, rejected = 0;
  for (const Gate& g : all) {
    for (const double radius : {0.0, 0.1, 0.25}) {
      const cfn::world::GateReach reach = cfn::world::gate_reach(g, radius);
      EXPECT_LT((reach.hi - reach.lo).maxCoeff(), std::max(g.width_m, g.height_m) + g.center.z() + 2.0)
          << "the box is no bigger than the gate and its posts";
      for (int k = 0; k < 20000; ++k) {
        const Vector3d a = g.center + Vector3d(uniform(-3, 3), uniform(-3, 3), uniform(-g.center.z(), 2.5));
        const Vector3d b = a + Vector3d(uniform(-0.5, 0.5), uniform(-0.5, 0.5), uniform(-0.5, 0.5));
        const bool hit = cfn::world::segment_hits_gate_frame(g, a, b, radius);
        const bool may = reach.may_meet(a, b);
        hits += hit ? 1 : 0;
        rejected += may ? 0 : 1;
        ASSERT_TRUE(!hit || may) << "gate at " << g.center.transpose() << ", radius " << radius << ", move "
                                 << a.transpose() << " -> " << b.transpose();
      }
      EXPECT_FALSE(reach.may_meet(g.center + Vector3d(10, 0, 0), g.center + Vector3d(10.5, 0.2, 0)));
    }
  }
  EXPECT_GT(hits, 1000) << "the moves must reach the frame and the posts often";
  EXPECT_GT(rejected, 20000) << "and the box must leave out many that cannot hit";
}

}  // namespace
