// `cfn eval`'s policies and table: a policy whose model is absent or broken is refused with an
// error naming the policy and the file, and its row says so instead of disappearing.
#include <gtest/gtest.h>

#include "host_sim/eval/eval_table.hpp"
#include "host_sim/eval/policy.hpp"
#include "tests/support/scratch.hpp"

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

namespace {

using namespace cfn::eval;
namespace fs = std::filesystem;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::string load_error(const PolicySpec& spec) {
  try {
    Policy::load(spec);
  } catch (const PolicyError& e) {
    return e.what();
  }
  return "";
}

TEST(EvalPolicy, AbsentModelIsRefusedNamingPolicyAndFile) {
  const auto spec = parse_policy("cfn=/nonexistent/cfn.cfnm", "/nonexistent/calib.txt");
  EXPECT_EQ(spec.kind, PolicyKind::CfnInt8);
  const std::string e = load_error(spec);
  EXPECT_TRUE(contains(e, "policy cfn")) << e;
  EXPECT_TRUE(contains(e, "/nonexistent/cfn.cfnm")) << e;
  EXPECT_TRUE(contains(e, "absent")) << e;
  EXPECT_TRUE(contains(load_error(parse_policy("cfn-float=/nonexistent/x.cfnm", "")), "absent"));
  EXPECT_TRUE(contains(load_error(parse_policy("end2end=/nonexistent/e.cfnm", "")), "absent"));
}

TEST(EvalPolicy, AnInt8CfnMayNameItsOwnCalibrationAfterAColon) {
  const auto own = parse_policy("cfn-flown=/m/flown.cfnm:/m/flown_calib.txt", "/m/cfn_calib.txt");
  EXPECT_EQ(own.kind, PolicyKind::CfnInt8);
  EXPECT_EQ(own.model, fs::path("/m/flown.cfnm"));
  EXPECT_EQ(own.calib, fs::path("/m/flown_calib.txt"));
  const auto shared = parse_policy("cfn=/m/cfn.cfnm", "/m/cfn_calib.txt");
  EXPECT_EQ(shared.calib, fs::path("/m/cfn_calib.txt")) << "without one, --cfn-calib's";
  EXPECT_THROW(parse_policy("cfn=/m/cfn.cfnm:", "/m/cfn_calib.txt"), PolicyError);
}

TEST(EvalPolicy, BrokenModelFileIsRefusedNamingTheFile) {
  const fs::path file = cfn::test_support::scratch_path("eval_broken.cfnm");
  std::ofstream(file) << "not a model";
  const std::string e = load_error(parse_policy("cfn-float=" + file.string(), ""));
  fs::remove(file);
  EXPECT_TRUE(contains(e, "policy cfn-float")) << e;
  EXPECT_TRUE(contains(e, file.string())) << e;
}

TEST(EvalPolicy, PidNeedsNoModelAndUnknownNamesAreErrors) {
  EXPECT_EQ(Policy::load(parse_policy("pid2", ""))->pilot(), "pid2");
  EXPECT_THROW(parse_policy("pid3", ""), PolicyError);
  EXPECT_THROW(parse_policy("cfn", ""), PolicyError);  // no =FILE
}

TEST(EvalTable, RowOfARefusedPolicyStaysAndSaysWhy) {
  EvalTable t;
  t.tracks = {"a", "b"};
  t.reference_time_s = {10.0, 20.0};
  t.reference_max_speed = {15.0, 16.0};
  EvalRow pid;
  pid.policy = "pid1";
  for (double time : {30.0, 50.0}) {
    EvalEntry e;
    e.flown = true;
    e.result.gates_passed = 3;
    e.result.gates_total = 4;
    e.result.resets = 1;
    e.result.time_s = time;
    pid.tracks.push_back(e);
  }
  EvalRow absent;
  absent.policy = "cfn";
  absent.why_not = "policy cfn: model file data/cfn.cfnm is absent";
  t.rows = {pid, absent};
  const std::string md = eval_markdown(t);
  EXPECT_TRUE(contains(md, "| reference (time-optimal, centerline) | 100 % · 10.00 s · 0 | 100 % · 20.00 s · 0 | 100 % | 15.00 | 0 |")) << md;
  EXPECT_TRUE(contains(md, "| pid1 | 75 % · 30.00 s · 1 | 75 % · 50.00 s · 1 | 75.0 % | 40.00 | 2 |")) << md;
  EXPECT_TRUE(contains(md, "| cfn | not flown: policy cfn: model file data/cfn.cfnm is absent |")) << md;
}

TEST(EvalTable, TheTrajectorySheetHasATilePerCellAndNamesAnUnreadablePlot) {
  const fs::path dir = cfn::test_support::fresh_scratch_dir("sheet");
  EvalTable t;
  t.tracks = {"a", "b"};
  t.reference_time_s = {1, 1};
  t.reference_max_speed = {1, 1};
  EvalRow flown;
  flown.policy = "pid1 · seed 2";
  EvalEntry e;
  e.flown = true;
  e.result.plot = dir / "absent.png";
  flown.tracks = {e, EvalEntry{}};
  flown.tracks[1].why_not = "the race threw";
  t.rows = {flown};
  std::string what;
  try {
    write_trajectory_sheet(t, dir / "sheet.png");
  } catch (const std::runtime_error& err) {
    what = err.what();
  }
  EXPECT_TRUE(contains(what, "absent.png: cannot read the trajectory plot")) << what;
  EXPECT_FALSE(fs::exists(dir / "sheet.png"));
  EvalRow refused;
  refused.policy = "cfn";
  refused.why_not = "policy cfn: model file absent";
  t.rows = {refused, refused};
  write_trajectory_sheet(t, dir / "sheet.png");
  const cv::Mat sheet = cv::imread((dir / "sheet.png").string());
  EXPECT_EQ(sheet.rows, 2 * (232 + 4) + 4);  // a row of tiles per table row
  EXPECT_EQ(sheet.cols, 200 + 2 * (272 + 4) + 4);  // the labels, then a tile per track
  fs::remove_all(dir);
}

}  // namespace

namespace {

EvalRow seed_row(const std::string& policy, std::vector<std::pair<int, int>> passed_resets, double time_s) {
  EvalRow r;
  r.policy = policy;
  for (const auto& [passed, resets] : passed_resets) {
    EvalEntry e;
    e.flown = true;
    e.result.gates_passed = passed;
    e.result.gates_total = 10;
    e.result.resets = resets;
    e.result.time_s = time_s;
    r.tracks.push_back(e);
  }
  return r;
}

}  // namespace

TEST(EvalTable, SeedGroupsSummariseOnePolicyAcrossItsSeeds) {
  EvalTable t;
  t.tracks = {"a", "b"};
  t.reference_time_s = {1, 1};
  t.reference_max_speed = {1, 1};
  t.rows = {seed_row("pid1", {{10, 0}, {10, 0}}, 50),          // no seed: no group
            seed_row("cfn-s1", {{10, 0}, {8, 2}}, 40),         // 90 %
            seed_row("pid2-8", {{5, 3}, {5, 3}}, 30),          // "-8" is not a seed
            seed_row("cfn-s2", {{6, 4}, {8, 2}}, 60),          // 70 %
            seed_row("cfn-s3", {{10, 0}, {10, 0}}, 50),        // 100 %
            seed_row("nb-s1", {{10, 0}, {10, 0}}, 45),         // one seed only: no row
            seed_row("pid1 · seed 2", {{9, 1}, {9, 1}}, 50),   // race seeds group too
            seed_row("pid1 · seed 3", {{7, 1}, {7, 1}}, 50)};
  EvalRow broken = seed_row("cfn-s4", {{10, 0}}, 40);
  broken.tracks.push_back(EvalEntry{});
  broken.tracks.back().why_not = "the race threw";
  t.rows.push_back(broken);
  const std::string md = seed_group_markdown(t);
  // cfn: 90, 70, 100 -> mean 86.7, sample sd 15.3, time (40 + 60 + 50) / 3, resets 2, 6, 0.
  EXPECT_TRUE(contains(md, "| cfn | 1, 2, 3 | 90.0, 70.0, 100.0 % | 86.7 % | 15.3 | 70.0 % | 100.0 % | 50.00 | 2, 6, 0 | 2.7 |"))
      << md;
  // pid1 · seed 2 and 3: 90 and 70 -> mean 80, sd 14.1.
  EXPECT_TRUE(contains(md, "| pid1 | 2, 3 | 90.0, 70.0 % | 80.0 % | 14.1 | 70.0 % | 90.0 % | 50.00 | 2, 2 | 2.0 |")) << md;
  EXPECT_FALSE(contains(md, "| nb |")) << md;
  EXPECT_FALSE(contains(md, "| pid2 |")) << md;
  EXPECT_TRUE(contains(md, "Left out of cfn (a cell not flown): cfn-s4")) << md;
  t.rows = {seed_row("cfn-s1", {{10, 0}, {8, 2}}, 40), seed_row("pid1", {{10, 0}, {10, 0}}, 50)};
  EXPECT_EQ(seed_group_markdown(t), "") << "one seed is not a group";
}

TEST(EvalTable, SeedPairsCompareTwoRecipesSeedBySeed) {
  EvalTable t;
  t.tracks = {"a", "b"};
  t.reference_time_s = {1, 1};
  t.reference_max_speed = {1, 1};
  t.rows = {seed_row("b-s1", {{10, 0}, {8, 2}}, 40),    // 90 %
            seed_row("b-s2", {{6, 4}, {8, 2}}, 60),     // 70 %
            seed_row("b-s3", {{10, 0}, {10, 0}}, 50),   // 100 %
            seed_row("b-s9", {{10, 0}, {10, 0}}, 50),   // no partner
            seed_row("nb-s3", {{9, 1}, {9, 1}}, 50),    // 90 %, listed first: pairs go by seed, not order
            seed_row("nb-s1", {{10, 0}, {8, 2}}, 50),   // 90 %
            seed_row("nb-s2", {{10, 0}, {10, 0}}, 50)};  // 100 %
  const std::string md = seed_group_markdown(t, {{"b", "nb"}, {"b", "absent"}});
  // Seeds 1, 2, 3: 0, -30, +10 points -> mean -6.7, sd 20.8; resets 2-2, 6-0, 0-2.
  // Seed 3 ahead, seed 1 tied, seed 2 behind.
  EXPECT_TRUE(contains(md, "| b − nb | 1, 2, 3 | +0.0, -30.0, +10.0 | -6.7 | 20.8 | 1 · 1 · 1 | +0, +6, -2 | +1.3 |")) << md;
  EXPECT_TRUE(contains(md, "| b − absent | fewer than two common fully flown seeds |")) << md;
}
