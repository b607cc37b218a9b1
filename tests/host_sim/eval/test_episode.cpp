// The episode's "leaves the track" rules, each way scripted on a small loop: a move of one
// physics step and what the classification says.
#include "host_sim/eval/episode.hpp"

#include "tests/host_sim/world/test_tracks.hpp"
#include "tests/support/scratch.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using cfn::eval::classify_leave;
using cfn::eval::LeaveReason;
using Event = cfn::world::Referee::Event;

namespace {

class LeaveTrack : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path file =
        cfn::world::testing::write_small_loop_track(cfn::test_support::scratch_path("episode-leave"));
    track_ = cfn::world::load_track(file);
    centerline_ = std::make_unique<cfn::world::Centerline>(track_.points());
    referee_ = std::make_unique<cfn::world::Referee>(track_, *centerline_);
  }
  LeaveReason classify(const Eigen::Vector3d& a, const Eigen::Vector3d& b, bool crashed = false, Event ev = {}) {
    return classify_leave(*referee_, track_.corridor_half_width_m, a, b, crashed, 0, ev);
  }
  // A point offset from gate 0's centre along its right / up / normal axes.
  Eigen::Vector3d at_gate(double right, double up, double along) const {
    const auto& g = referee_->gates()[0];
    return g.center + right * g.right + up * g.up + along * g.normal;
  }

  cfn::world::Track track_;
  std::unique_ptr<cfn::world::Centerline> centerline_;
  std::unique_ptr<cfn::world::Referee> referee_;
};

}  // namespace

TEST_F(LeaveTrack, AMoveAlongTheCenterlineStaysOnTrack) {
  EXPECT_EQ(classify({5.0, 0.0, 2.5}, {5.01, 0.0, 2.5}), LeaveReason::None);
}

TEST_F(LeaveTrack, ACrashLeavesTheTrack) {
  EXPECT_EQ(classify({5.0, 0.0, 2.5}, {5.01, 0.0, 2.5}, true), LeaveReason::Crashed);
}

TEST_F(LeaveTrack, TouchingTheGroundLeavesTheTrack) {
  EXPECT_EQ(classify({5.0, 0.0, 0.01}, {5.01, 0.0, 0.0}), LeaveReason::Ground);
}

TEST_F(LeaveTrack, StrayingOutOfTheCorridorLeavesTheTrack) {
  EXPECT_EQ(classify({5.0, 2.9, 2.5}, {5.0, 3.1, 2.5}), LeaveReason::Corridor);
}

TEST_F(LeaveTrack, CrossingTheGatePlaneOutsideItsOpeningIsKnownAtOnce) {
  // 1.8 m to the side of a 2.5 m wide opening: still inside the 3 m corridor.
  EXPECT_EQ(classify(at_gate(1.8, 0.0, -0.01), at_gate(1.8, 0.0, 0.01)), LeaveReason::GatePlaneMiss);
  EXPECT_EQ(classify(at_gate(0.0, 1.5, -0.01), at_gate(0.0, 1.5, 0.01)), LeaveReason::GatePlaneMiss) << "above";
  // Through the opening is no miss (the referee's pass comes with it).
  Event pass;
  pass.kind = Event::GatePassed;
  pass.passed = true;
  EXPECT_EQ(classify(at_gate(0.5, 0.0, -0.01), at_gate(0.5, 0.0, 0.01), false, pass), LeaveReason::None);
  EXPECT_EQ(classify(at_gate(0.5, 0.0, -0.01), at_gate(0.5, 0.0, 0.01)), LeaveReason::None);
}

TEST_F(LeaveTrack, TheRefereesGateTimeoutLeavesTheTrack) {
  Event miss;
  miss.kind = Event::GateMissed;
  EXPECT_EQ(classify({5.0, 0.0, 2.5}, {5.01, 0.0, 2.5}, false, miss), LeaveReason::GateTimeout);
}
