// Pilot gain files (host_sim/eval/pilot_gains.hpp): what a file sets and keeps, every way a file
// is refused, and a retuned PID2 flown as an eval policy.
#include "host_sim/eval/pilot_gains.hpp"
#include "host_sim/eval/policy.hpp"
#include "host_sim/eval/race.hpp"
#include "tests/support/scratch.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace cfn::eval {
namespace {

namespace fs = std::filesystem;
using fx::Q16;

std::string parse_error(const std::string& text) {
  try {
    parse_pilot_gains(text, pilot::default_pid2_gains(), "pid2.gains");
  } catch (const PilotGainsError& e) {
    return e.what();
  }
  return "(no error)";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(PilotGains, AFileSetsTheFieldsItNamesAndKeepsTheRest) {
  const pilot::RacingPilotGains base = pilot::default_pid2_gains();
  const pilot::RacingPilotGains g = parse_pilot_gains(
      "# slower PID2\n\n  cruise_speed_m_s 9.5   # m/s\ncruise_elevator 0.5\ntarget_waypoint 2\n", base, "f");
  EXPECT_EQ(g.cruise_speed_m_s.raw(), Q16::from_milli(9500).raw());
  EXPECT_EQ(g.cruise_elevator.raw(), 32768);
  EXPECT_EQ(g.target_waypoint, 2U);
  EXPECT_EQ(g.heading_waypoint, 2U);  // not named: the nose stays on the moved target
  EXPECT_EQ(g.heading_gain.raw(), base.heading_gain.raw());
  EXPECT_EQ(g.hover_throttle.raw(), base.hover_throttle.raw());
  EXPECT_EQ(g.min_cos_tilt.raw(), base.min_cos_tilt.raw());
  // A value rounds to the nearest 1/65536, as the pilot table holds it.
  EXPECT_EQ(parse_pilot_gains("heading_gain 0.00001\n", base, "f").heading_gain.raw(), 1);
}

TEST(PilotGains, AHeadingWaypointPointsTheNoseApartFromTheTarget) {
  const pilot::RacingPilotGains base = pilot::default_pid2_gains();
  const pilot::RacingPilotGains nose = parse_pilot_gains("heading_waypoint 1\n", base, "f");
  EXPECT_EQ(nose.heading_waypoint, 1U);
  EXPECT_EQ(nose.target_waypoint, base.target_waypoint);
  const pilot::RacingPilotGains both = parse_pilot_gains("heading_waypoint 0\ntarget_waypoint 2\n", base, "f");
  EXPECT_EQ(both.heading_waypoint, 0U);
  EXPECT_EQ(both.target_waypoint, 2U);
  EXPECT_TRUE(contains(parse_error("heading_waypoint 5\n"), "'heading_waypoint' = 5 is outside [0, 4]"));
}

TEST(PilotGains, FormattedGainsReadBackToTheSameBits) {
  for (const pilot::RacingPilotGains& g : {pilot::default_pid1_gains(), pilot::default_pid2_gains()}) {
    const std::string text = format_pilot_gains(g);
    // Read over the other pilot, so every field has to come from the text.
    const pilot::RacingPilotGains back = parse_pilot_gains(text, pilot::RacingPilotGains{}, "f");
    EXPECT_EQ(format_pilot_gains(back), text);
    EXPECT_EQ(back.cruise_elevator.raw(), g.cruise_elevator.raw());
    EXPECT_EQ(back.target_waypoint, g.target_waypoint);
    EXPECT_EQ(back.heading_waypoint, g.heading_waypoint);
  }
}

TEST(PilotGains, BadFilesAreRefusedNamingTheLineAndTheField) {
  EXPECT_TRUE(contains(parse_error("cruise_speed 10\n"), "pid2.gains:1: unknown gain 'cruise_speed'"));
  EXPECT_TRUE(contains(parse_error("cruise_speed 10\n"), "cruise_speed_m_s"));  // lists the known names
  EXPECT_TRUE(contains(parse_error("\nheading_gain\n"), "pid2.gains:2: 'heading_gain' has no value"));
  EXPECT_TRUE(contains(parse_error("heading_gain 1 2\n"), "one value expected, also got '2'"));
  EXPECT_TRUE(contains(parse_error("heading_gain 1.5x\n"), "'heading_gain': '1.5x' is not a number"));
  EXPECT_TRUE(contains(parse_error("heading_gain nan\n"), "is not a number"));
  EXPECT_TRUE(contains(parse_error("cruise_speed_m_s 80\n"), "'cruise_speed_m_s' = 80 is outside [0, 50]"));
  EXPECT_TRUE(contains(parse_error("hover_throttle -0.1\n"), "outside [0, 1]"));
  EXPECT_TRUE(contains(parse_error("target_waypoint 5\n"), "outside [0, 4]"));
  EXPECT_TRUE(contains(parse_error("target_waypoint 1.5\n"), "a waypoint index (a whole number)"));
  EXPECT_TRUE(contains(parse_error("speed_gain 1\nspeed_gain 2\n"), "pid2.gains:2: 'speed_gain' is set twice"));
  try {
    read_pilot_gains("/nonexistent/pid2.gains", pilot::default_pid2_gains());
    ADD_FAILURE() << "a missing file must be refused";
  } catch (const PilotGainsError& e) {
    EXPECT_TRUE(contains(e.what(), "/nonexistent/pid2.gains: cannot read")) << e.what();
  }
}

TEST(PilotGains, AnEvalPolicyFliesTheRetunedPilotAndRefusesABrokenFile) {
  const fs::path dir = cfn::test_support::fresh_scratch_dir("pilot-gains");
  const fs::path slow = dir / "pid2-slow.gains";
  std::ofstream(slow) << "cruise_speed_m_s 6\ncruise_elevator 0.22\n";
  const fs::path broken = dir / "broken.gains";
  std::ofstream(broken) << "cruise_speed_m_s fast\n";

  auto fly = [&](const std::string& policy) {
    const auto p = Policy::load(parse_policy(policy, {}));
    auto link = p->firmware({});
    RaceOptions o;
    o.track_file = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/test/test-01-oval.json";
    o.pilot = p->pilot();
    o.time_limit_s = 8.0;
    o.time_limit_ends_race = true;
    o.show_progress = false;
    o.out_dir = dir;
    o.run_name = p->spec().name;
    return run_race(o, *link);
  };
  const RaceResult stock = fly("pid2"), retuned = fly("pid2-slow=" + slow.string());
  EXPECT_GT(stock.mean_speed_m_s, 7.0);
  EXPECT_LT(retuned.mean_speed_m_s, 6.5);  // cruising at 6 m/s, not 12

  auto load_error = [](const std::string& policy) {
    try {
      Policy::load(parse_policy(policy, {}));
    } catch (const PolicyError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string bad = load_error("pid2-x=" + broken.string());
  EXPECT_TRUE(contains(bad, "policy pid2-x")) << bad;
  EXPECT_TRUE(contains(bad, broken.string() + ":1: 'cruise_speed_m_s': 'fast' is not a number")) << bad;
  EXPECT_TRUE(contains(load_error("pid2-x=" + (dir / "absent.gains").string()), "pilot gains file"));
  EXPECT_TRUE(contains(load_error("pid2-x"), "pid2-x=GAINS_FILE"));
  EXPECT_TRUE(contains(load_error("pid2=" + slow.string()), "give a retuned pilot its own name"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cfn::eval
