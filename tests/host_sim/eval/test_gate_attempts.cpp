// Gate attempts read back from a flight log (host_sim/eval/gate_attempts.hpp): each attempt is
// classed by what came before it (the start, a pass, a reset at a missed gate), joined events
// and the finish's own event count, and a log that is not whole or not a flight log is refused
// by line.
#include "host_sim/eval/gate_attempts.hpp"

#include <gtest/gtest.h>

#include <sstream>
#include <string>

using cfn::eval::count_gate_attempts;
using cfn::eval::GateAttempts;
using cfn::eval::GateAttemptsError;

namespace {

// A flight log with the real header's last columns; one row per event given.
std::string log_of(const std::vector<std::string>& events) {
  std::string s = "time_s,x_m,on_track,event\n";
  double t = 0.0;
  s += "0.000,0,1,\n";
  for (const std::string& e : events) {
    t += 1.0;
    s += std::to_string(t) + ",1,1," + e + "\n";
    s += std::to_string(t + 0.5) + ",2,1,\n";
  }
  return s + "# truth frames: 3 of 9 camera frames\n";
}

GateAttempts count(const std::string& text) {
  std::istringstream in(text);
  return count_gate_attempts(in, "f.csv");
}

std::string refusal(const std::string& text) {
  try {
    count(text);
  } catch (const GateAttemptsError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(GateAttempts, EachAttemptIsClassedByWhatCameBeforeIt) {
  // start -> pass 0; in flight: pass 1, miss 2; restart: pass 3; in flight: miss 4 (with a crash
  // in the same row); restart: miss 5; restart: the finish's pass 6.
  const GateAttempts a =
      count(log_of({"pass:0", "pass:1", "miss:2", "pass:3", "crash", "crash;miss:4", "miss:5", "finish:pass:6"}));
  EXPECT_EQ(a.after_start.attempts, 1);
  EXPECT_EQ(a.after_start.passed, 1);
  EXPECT_EQ(a.after_pass.attempts, 3);  // pass 1, miss 2, miss 4
  EXPECT_EQ(a.after_pass.passed, 1);
  EXPECT_EQ(a.after_reset.attempts, 3);  // pass 3, miss 5, pass 6
  EXPECT_EQ(a.after_reset.passed, 2);
  GateAttempts sum = a;
  sum += a;
  EXPECT_EQ(sum.after_reset.attempts, 6);
  EXPECT_EQ(sum.after_pass.passed, 2);
}

TEST(GateAttempts, ARaceMissingItsFirstGateRestartsFromThere) {
  const GateAttempts a = count(log_of({"miss:0", "finish:miss:1"}));
  EXPECT_EQ(a.after_start.attempts, 1);
  EXPECT_EQ(a.after_start.passed, 0);
  EXPECT_EQ(a.after_reset.attempts, 1);
  EXPECT_EQ(a.after_reset.passed, 0);
  EXPECT_EQ(a.after_pass.attempts, 0);
}

TEST(GateAttempts, LogsThatAreNotWholeFlightLogsAreRefusedByLine) {
  EXPECT_NE(refusal("").find("f.csv: empty"), std::string::npos);
  EXPECT_NE(refusal("time_s,x_m\n0,1\n").find("f.csv:1: no 'event' column"), std::string::npos);
  EXPECT_NE(refusal(log_of({"pass:0"}) + "# incomplete: the race did not finish\n").find("f.csv:6: the log says it is incomplete"),
            std::string::npos);
  EXPECT_NE(refusal(log_of({"pass:x"})).find("f.csv:3: gate event 'pass:x' names no gate number"), std::string::npos);
  EXPECT_NE(refusal("time_s,x_m,on_track,event\n0,1,pass:0\n").find("f.csv:2: 3 fields, the header has 4"),
            std::string::npos);
  EXPECT_THROW(count_gate_attempts(std::filesystem::path("/nonexistent/log.csv")), GateAttemptsError);
}

TEST(GateAttempts, ATrackFamilyIsItsNameUpToTheNumber) {
  EXPECT_EQ(cfn::eval::track_family("gen-val-03-loop"), "gen-val");
  EXPECT_EQ(cfn::eval::track_family("train-01-rounded-rectangle"), "train");
  EXPECT_EQ(cfn::eval::track_family("gen-course-val-01-course"), "gen-course-val");
  EXPECT_EQ(cfn::eval::track_family("short-a"), "short-a");
  EXPECT_EQ(cfn::eval::track_family("07-slalom"), "07-slalom");
}
