// The race runner end to end (in-process firmware): determinism, the outputs a race writes,
// and the character of the two PID pilots.
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/race.hpp"

#include "tests/host_sim/world/test_tracks.hpp"
#include "tests/support/scratch.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using cfn::eval::RaceOptions;
using cfn::eval::RaceResult;

namespace {

const fs::path kOval = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/test/test-01-oval.json";

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string last_line(const std::string& text) {
  const auto end = text.find_last_not_of('\n');
  const auto start = text.rfind('\n', end);
  return text.substr(start == std::string::npos ? 0 : start + 1, end - (start == std::string::npos ? 0 : start + 1) + 1);
}

// A small one-lap loop (about 70 m, two gates) that PID1 flies in well under 20 s.
fs::path write_small_track(const fs::path& dir) { return cfn::world::testing::write_small_loop_track(dir); }

// PID1 on a fresh small loop in `dir` (emptied first), its outputs in dir/out.
RaceOptions pid1_on_small_track(const fs::path& dir) {
  fs::remove_all(dir);
  RaceOptions o;
  o.track_file = write_small_track(dir);
  o.pilot = "pid1";
  o.show_progress = false;
  o.out_dir = dir / "out";
  return o;
}

RaceResult fly(RaceOptions o) {
  cfn::bridge::InProcessLink link;
  return cfn::eval::run_race(o, link);
}

}  // namespace

TEST(Race, SameRaceTwiceGivesByteIdenticalFlightLogs) {
  const fs::path out = cfn::test_support::scratch_path("race-determinism");
  fs::remove_all(out);
  RaceOptions o;
  o.track_file = kOval;
  o.pilot = "pid2";
  o.camera = true;  // rendering runs alongside and must not disturb the flight
  o.time_limit_s = 4.0;
  o.time_limit_ends_race = true;
  o.show_progress = false;
  o.out_dir = out;
  o.run_name = "first";
  const RaceResult a = fly(o);
  o.run_name = "second";
  const RaceResult b = fly(o);
  const std::string log_a = read_file(a.flight_log);
  ASSERT_GT(log_a.size(), 1000u);
  EXPECT_EQ(log_a, read_file(b.flight_log));
  EXPECT_EQ(read_file(a.plot), read_file(b.plot));
  fs::remove_all(out);
}

TEST(Race, AFinishedRaceWritesACompleteLogAPlotAndItsScoreRow) {
  const fs::path dir = cfn::test_support::scratch_path("race-outputs");
  RaceOptions o = pid1_on_small_track(dir);
  const RaceResult r = fly(o);

  EXPECT_TRUE(r.finished);
  EXPECT_EQ(r.gates_total, 2);
  EXPECT_EQ(r.gates_passed, 2) << "PID1 passes both gates of an easy loop";
  EXPECT_EQ(r.resets, 0);
  EXPECT_GT(r.time_s, 5.0);
  EXPECT_LT(r.time_s, 30.0);

  const std::string log = read_file(r.flight_log);
  EXPECT_EQ(log.rfind("time_s,x_m,y_m,z_m,", 0), 0u) << "the CSV starts with its header";
  EXPECT_EQ(log.find("# incomplete"), std::string::npos) << last_line(log);
  EXPECT_NE(log.find(",pass:0"), std::string::npos);
  // The last gate of the last lap ends the race, and the event names it and its fate.
  // (small-loop: one lap of two gates, so the last is gate 1.)
  EXPECT_NE(log.find(",finish:pass:1"), std::string::npos) << last_line(log);
  // One row per firmware step (500 Hz) plus the header.
  const auto rows = static_cast<double>(std::count(log.begin(), log.end(), '\n') - 1);
  EXPECT_NEAR(rows, r.time_s * 500.0, 2.0);

  const cv::Mat plot = cv::imread(r.plot.string());
  ASSERT_FALSE(plot.empty()) << r.plot;
  EXPECT_GT(plot.cols, 200);
  EXPECT_NE(cfn::eval::result_row(r).find("| small-loop | pid1 | 1.000 | 2/2 |"), std::string::npos)
      << cfn::eval::result_row(r);
  fs::remove_all(dir);
}

TEST(Race, Pid2FliesFarFasterThanPid1) {
  // The paper's character: the aggressive pilot's mean speed is well above twice the
  // conservative one's (it may miss gates doing so; that is the point of the CFN).
  const fs::path dir = cfn::test_support::scratch_path("race-character");
  fs::remove_all(dir);
  RaceOptions o;
  o.track_file = kOval;
  o.show_progress = false;
  o.out_dir = dir;
  o.time_limit_s = 12.0;
  o.time_limit_ends_race = true;
  o.pilot = "pid1";
  const RaceResult slow = fly(o);
  o.pilot = "pid2";
  const RaceResult fast = fly(o);
  EXPECT_GT(fast.mean_speed_m_s, 2.0 * slow.mean_speed_m_s)
      << "pid1 " << slow.mean_speed_m_s << " m/s, pid2 " << fast.mean_speed_m_s << " m/s";
  fs::remove_all(dir);
}

// RaceOptions::physics: the default (one RungeKutta3 step per 2 ms firmware step) flies the race
// the step before it (RungeKutta2 every 1 ms) flies, to within a few centimetres, and the option
// really reaches the physics (the flight logs differ). Both logs have one row per firmware
// step, at the same times, up to the finish.
TEST(Race, TheRk3DefaultFliesTheRk2StepsRaceWithinCentimetres) {
  const fs::path dir = cfn::test_support::scratch_path("race-physics");
  RaceOptions o = pid1_on_small_track(dir);
  EXPECT_EQ(o.physics, cfn::eval::PhysicsStep::Rk3Every2ms);
  o.run_name = "rk3";
  const RaceResult rk3 = fly(o);
  o.physics = cfn::eval::PhysicsStep::Rk2Every1ms;
  o.run_name = "rk2";
  const RaceResult rk2 = fly(o);
  EXPECT_TRUE(rk2.finished && rk3.finished);
  EXPECT_EQ(rk3.gates_passed, rk2.gates_passed);
  EXPECT_EQ(rk3.resets, 0);
  EXPECT_NEAR(rk3.time_s, rk2.time_s, 0.02);
  std::ifstream a(rk2.flight_log), b(rk3.flight_log);
  std::string la, lb;
  std::getline(a, la);
  std::getline(b, lb);  // headers
  double max_gap_m = 0.0;
  long rows = 0, same_rows = 0;
  while (std::getline(a, la) && std::getline(b, lb)) {
    std::array<double, 4> va{}, vb{};  // time, x, y, z
    ASSERT_EQ(std::sscanf(la.c_str(), "%lf,%lf,%lf,%lf", &va[0], &va[1], &va[2], &va[3]), 4) << la;
    ASSERT_EQ(std::sscanf(lb.c_str(), "%lf,%lf,%lf,%lf", &vb[0], &vb[1], &vb[2], &vb[3]), 4) << lb;
    if (va[0] != vb[0]) break;  // the finish's own row, at the physics step that passed the line
    max_gap_m = std::max(max_gap_m, std::hypot(va[1] - vb[1], va[2] - vb[2], va[3] - vb[3]));
    same_rows += la == lb ? 1 : 0;
    ++rows;
  }
  EXPECT_GT(rows, 1000);
  EXPECT_LT(max_gap_m, 0.05);
  EXPECT_LT(same_rows, rows / 2) << "the option did not reach the physics";
  fs::remove_all(dir);
}

TEST(PhysicsStep, NamesParseBackAndAnUnknownNameIsAnErrorNamingBoth) {
  for (const auto p : {cfn::eval::PhysicsStep::Rk2Every1ms, cfn::eval::PhysicsStep::Rk3Every2ms}) {
    EXPECT_EQ(cfn::eval::parse_physics_step(cfn::eval::physics_step_name(p)), p);
  }
  try {
    cfn::eval::parse_physics_step("rk4");
    FAIL() << "rk4 was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'rk4'"), std::string::npos) << what;
    EXPECT_NE(what.find("rk2-1ms"), std::string::npos) << what;
    EXPECT_NE(what.find("rk3-2ms"), std::string::npos) << what;
  }
}

TEST(Race, AnUnknownPilotIsAnErrorNamingIt) {
  RaceOptions o;
  o.track_file = kOval;
  o.pilot = "pid3";
  o.show_progress = false;
  o.out_dir = cfn::test_support::scratch_path("race-bad-pilot");
  try {
    fly(o);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("pid3"), std::string::npos) << e.what();
  }
}
