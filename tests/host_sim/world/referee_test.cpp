// The referee: gates in order through their opening, the 10 s reset rule, the finish after the
// last gate of the last lap, the score, progress and the on-track flag. Scripted vehicles,
// simulated time t = k * dt with integer k.
#include "host_sim/world/referee.hpp"

#include "tests/host_sim/world/test_tracks.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace {

using cfn::world::Referee;
using Event = cfn::world::Referee::Event;
using Eigen::Vector3d;
using cfn::world::Gate;

constexpr double kDt_s = 0.01;
constexpr double kSpeed_m_s = 20.0;  // a lap of the stadium (214 m) in under 11 s

class RefereeTest : public ::testing::Test {
 protected:
  cfn::world::Track track = cfn::world::testing::stadium_track();  // 3 gates, 2 laps
  cfn::world::Centerline centerline{track.points()};
  Referee referee{track, centerline};
  const std::vector<cfn::world::Gate>& gates = referee.gates();
};

TEST_F(RefereeTest, HoveringStillMissesTheFirstGateAfterExactlyTenSeconds) {
  const Vector3d start = track.path[0].pos;
  for (int k = 1; k < 1000; ++k)
    ASSERT_EQ(referee.step(k * kDt_s, start, start).kind, Event::None) << "t = " << k * kDt_s;
  const Event ev = referee.step(1000 * kDt_s, start, start);
  EXPECT_EQ(ev.kind, Event::GateMissed);
  EXPECT_EQ(ev.gate, 0);
  EXPECT_EQ(ev.lap, 0);
  EXPECT_FALSE(ev.passed);
  EXPECT_LT((ev.reset_position - gates[0].center).norm(), 1e-12);
  EXPECT_NEAR(ev.reset_yaw_rad, 0.0, 1e-9);  // the bottom straight heads east
  const auto score = referee.score();
  EXPECT_EQ(score.resets, 1);
  EXPECT_EQ(score.passed, 0);
  EXPECT_EQ(score.total, 6);
  EXPECT_DOUBLE_EQ(score.time_s, 10.0);
  EXPECT_EQ(referee.next_gate(), 1);
  EXPECT_DOUBLE_EQ(referee.progress_s(), gates[0].s);  // progress jumps to the missed gate
  EXPECT_FALSE(referee.finished());
}

TEST_F(RefereeTest, AfterAResetTheFollowingGateHasTenSecondsFromTheResetAndTheClockRunsOn) {
  const Vector3d start = track.path[0].pos;
  int k = 1;
  for (; referee.step(k * kDt_s, start, start).kind == Event::None; ++k) {}
  ASSERT_EQ(k, 1000);
  const Vector3d at_gate0 = gates[0].center;
  for (++k; k < 2000; ++k) ASSERT_EQ(referee.step(k * kDt_s, at_gate0, at_gate0).kind, Event::None);
  const Event ev = referee.step(2000 * kDt_s, at_gate0, at_gate0);
  EXPECT_EQ(ev.kind, Event::GateMissed);
  EXPECT_EQ(ev.gate, 1);
  EXPECT_EQ(referee.score().resets, 2);
  EXPECT_DOUBLE_EQ(referee.score().time_s, 20.0);
  EXPECT_EQ(referee.next_gate(), 2);
}

TEST_F(RefereeTest, FlyingTheCenterlinePassesEveryGateInOrderAndFinishesAfterTheLastLap) {
  std::vector<Event> events;
  Vector3d prev = centerline.position(0.0);
  int k = 1;
  for (; k < 100000 && !referee.finished(); ++k) {
    const double t = k * kDt_s;
    const Vector3d cur = centerline.position(kSpeed_m_s * t);
    const Event ev = referee.step(t, prev, cur);
    if (ev.kind != Event::None) events.push_back(ev);
    EXPECT_LT(std::abs(referee.progress_s() - centerline.wrap(kSpeed_m_s * t)), 1e-3) << "t = " << t;
    prev = cur;
  }
  ASSERT_EQ(events.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(events[i].kind, i < 5 ? Event::GatePassed : Event::Finished) << "event " << i;
    EXPECT_EQ(events[i].gate, i % 3) << "event " << i;
    EXPECT_EQ(events[i].lap, i / 3) << "event " << i;
    EXPECT_TRUE(events[i].passed) << "event " << i;
  }
  const auto score = referee.score();
  EXPECT_EQ(score.passed, 6);
  EXPECT_EQ(score.total, 6);
  EXPECT_EQ(score.resets, 0);
  EXPECT_DOUBLE_EQ(score.fraction(), 1.0);
  const double expected_time = (centerline.length() + gates[2].s) / kSpeed_m_s;
  EXPECT_NEAR(score.time_s, expected_time, kDt_s + 1e-9);
  EXPECT_EQ(referee.lap(), 2);
  // After the finish nothing changes.
  EXPECT_EQ(referee.step(k * kDt_s, prev, prev + Vector3d(1, 0, 0)).kind, Event::None);
  EXPECT_DOUBLE_EQ(referee.score().time_s, score.time_s);
}

TEST_F(RefereeTest, HoveringAllRaceMissesEveryGateAndEndsWithTheLastMiss) {
  Vector3d pos = track.path[0].pos;
  std::vector<Event> events;
  for (int k = 1; k <= 7000 && !referee.finished(); ++k) {
    const Event ev = referee.step(k * kDt_s, pos, pos);
    if (ev.kind == Event::None) continue;
    events.push_back(ev);
    if (ev.kind == Event::GateMissed) pos = ev.reset_position;  // reset at rest at the gate
  }
  ASSERT_EQ(events.size(), 6u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(events[i].kind, Event::GateMissed) << "event " << i;
  EXPECT_EQ(events[5].kind, Event::Finished);
  EXPECT_FALSE(events[5].passed);
  EXPECT_EQ(events[5].gate, 2);
  EXPECT_EQ(events[5].lap, 1);
  const auto score = referee.score();
  EXPECT_EQ(score.passed, 0);
  EXPECT_EQ(score.resets, 6);
  EXPECT_DOUBLE_EQ(score.time_s, 60.0);
  EXPECT_DOUBLE_EQ(score.fraction(), 0.0);
}

TEST_F(RefereeTest, APassRestartsTheTenSecondsAndAMissThenResetsAtTheNextGate) {
  // Fly to s = 35 (through gate 0 at s = 30), then hover there.
  Vector3d prev = centerline.position(0.0);
  int k = 1;
  double t_pass = -1.0;
  for (; kSpeed_m_s * k * kDt_s <= 35.0; ++k) {
    const Vector3d cur = centerline.position(kSpeed_m_s * k * kDt_s);
    if (referee.step(k * kDt_s, prev, cur).kind == Event::GatePassed) t_pass = k * kDt_s;
    prev = cur;
  }
  ASSERT_GT(t_pass, 0.0);
  const int k_pass = static_cast<int>(std::lround(t_pass / kDt_s));
  Event ev;
  for (; (ev = referee.step(k * kDt_s, prev, prev)).kind == Event::None; ++k) {}
  EXPECT_EQ(ev.kind, Event::GateMissed);
  EXPECT_EQ(ev.gate, 1);
  EXPECT_EQ(k, k_pass + 1000);  // exactly 10 s after the pass
  // Reset at gate 1 and fly on along the track: gate 2 is next and counts.
  prev = ev.reset_position;
  double s = gates[1].s;
  bool passed_gate2 = false;
  for (++k; !passed_gate2 && k < 100000; ++k) {
    s += kSpeed_m_s * kDt_s;
    const Vector3d cur = centerline.position(s);
    const Event e = referee.step(k * kDt_s, prev, cur);
    if (e.kind == Event::GatePassed) {
      EXPECT_EQ(e.gate, 2);
      passed_gate2 = true;
    }
    prev = cur;
  }
  EXPECT_TRUE(passed_gate2);
  EXPECT_EQ(referee.score().passed, 2);
  EXPECT_EQ(referee.score().resets, 1);
}

TEST_F(RefereeTest, ACrashedVehicleIsNotCreditedWithThePass) {
  // A vehicle that hits the frame within a few cm of the opening may still have its centre
  // cross the opening in that step: it crashed, so it is no pass, and the gate is missed later.
  cfn::world::Referee ref(track, centerline);
  const auto& g = ref.gates()[0];
  const Vector3d before = g.center - 0.5 * g.normal + 0.97 * g.right, after = g.center + 0.5 * g.normal + 0.97 * g.right;
  ASSERT_TRUE(cfn::world::segment_crosses_gate_opening(g, before, after));
  EXPECT_EQ(ref.step(1.0, before, after, /*crashed=*/true).kind, cfn::world::Referee::Event::None);
  EXPECT_EQ(ref.score().passed, 0);
  EXPECT_EQ(ref.step(10.0, after, after, true).kind, cfn::world::Referee::Event::GateMissed);
  // The same move without a crash is a pass.
  cfn::world::Referee clean(track, centerline);
  EXPECT_EQ(clean.step(1.0, before, after).kind, cfn::world::Referee::Event::GatePassed);
}

TEST_F(RefereeTest, GatesOutOfOrderOrBackwardsDoNotCount) {
  const Gate& g1 = gates[1];
  EXPECT_EQ(referee.step(0.01, g1.center - 0.5 * g1.normal, g1.center + 0.5 * g1.normal).kind,
            Event::None);
  EXPECT_EQ(referee.next_gate(), 0);
  const auto& g0 = gates[0];
  EXPECT_EQ(referee.step(0.02, g0.center + 0.5 * g0.normal, g0.center - 0.5 * g0.normal).kind,
            Event::None);
  EXPECT_EQ(referee.score().passed, 0);
  EXPECT_EQ(referee.step(0.03, g0.center - 0.5 * g0.normal, g0.center + 0.5 * g0.normal).kind,
            Event::GatePassed);
}

TEST_F(RefereeTest, OnTrackMeansInsideTheCorridorAboveTheGroundAndNotCrashed) {
  const Vector3d on_line = centerline.position(0.0);  // (-30, 0, 2), corridor 3 m
  EXPECT_TRUE(referee.on_track(on_line, false));
  EXPECT_TRUE(referee.on_track(on_line + Vector3d(0, 2.9, 0), false));
  EXPECT_FALSE(referee.on_track(on_line + Vector3d(0, 3.1, 0), false));
  EXPECT_TRUE(referee.on_track(on_line + Vector3d(0, 0, 2.9), false));
  EXPECT_FALSE(referee.on_track(on_line, true));
  // 2.1 m below the centerline is inside the corridor's radius but underground.
  EXPECT_FALSE(referee.on_track(on_line + Vector3d(0, 0, -2.1), false));
  EXPECT_TRUE(referee.on_track(on_line + Vector3d(0, 0, -1.9), false));
}

// The referee reuses one projection for its progress and the corridor test while the position
// and the hint's table anchor are the same; the corridor test must still answer as a projection
// made afresh from the progress just found would. Points on the corridor's very edge (where the
// last bits of a projection decide), along a flight whose steps cross table intervals.
TEST_F(RefereeTest, OnTrackAfterAStepAnswersAsAFreshProjectionFromTheNewProgress) {
  const double w = track.corridor_half_width_m;
  int compared = 0, inside = 0;
  Vector3d prev = centerline.position(0.0);
  for (int k = 1; k < 4000; ++k) {
    const double s = 0.013 * k;  // about one table interval a step, sometimes none, sometimes two
    const Vector3d t = centerline.tangent(s);
    const Vector3d side = t.cross(Vector3d::UnitZ()).normalized();
    const Vector3d cur = centerline.position(s) + (k % 2 ? 1.0 : -1.0) * w * side;
    referee.step(kDt_s * k, prev, cur);
    const double fresh_s = centerline.project(cur, referee.progress_s());
    const bool fresh = (cur - centerline.position(fresh_s)).norm() <= w;
    ASSERT_EQ(referee.on_track(cur, false), fresh) << "step " << k << " at s " << s;
    ++compared;
    inside += fresh ? 1 : 0;
    prev = cur;
  }
  // The edge cases go both ways, so the comparison decides something.
  EXPECT_GT(inside, compared / 10);
  EXPECT_LT(inside, compared - compared / 10);
}

}  // namespace


