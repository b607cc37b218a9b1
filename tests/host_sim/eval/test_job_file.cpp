// Job grids for clusters (host_sim/eval/job_file.hpp, eval_grid.hpp, learn_sweep.hpp): shares,
// the job file's text round trip, and a merge that refuses missing, unfinished, duplicated and
// foreign shards with a message naming what to re-run.
#include <gtest/gtest.h>

#include "host_sim/eval/eval_grid.hpp"
#include "host_sim/eval/job_file.hpp"
#include "host_sim/eval/learn_sweep.hpp"
#include "tests/support/scratch.hpp"

#include <filesystem>
#include <fstream>
#include <set>

namespace {

using namespace cfn::eval;
namespace fs = std::filesystem;
using cfn::test_support::fresh_scratch_dir;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// A grid of `jobs` jobs whose row for job i is "i<TAB>value-i".
JobFile grid_file(std::size_t jobs, std::optional<Shard> shard, const std::string& grid = "00000000000000aa") {
  JobFile f;
  f.kind = "test-jobs";
  f.grid = grid;
  f.jobs = jobs;
  f.shard = shard;
  f.meta = {"note a header line"};
  f.columns = "job\tvalue";
  for (std::size_t i = 0; i < jobs; ++i) {
    if (!shard || shard->owns(i)) f.rows[i] = join_fields({std::to_string(i), "value-" + std::to_string(i)});
  }
  return f;
}

void write_shards(const fs::path& dir, std::size_t jobs, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) write_job_file(grid_file(jobs, Shard{k, n}), shard_file_name(dir, "jobs", {k, n}));
}

TEST(Shard, ParsesKOfNFromZeroAndRefusesTheRest) {
  const Shard s = parse_shard("2/5");
  EXPECT_EQ(s.k, 2u);
  EXPECT_EQ(s.n, 5u);
  EXPECT_TRUE(s.owns(7));
  EXPECT_FALSE(s.owns(8));
  EXPECT_TRUE(contains(error_of([] { parse_shard("5/5"); }), "K counts from 0"));
  EXPECT_TRUE(contains(error_of([] { parse_shard("0/0"); }), "N must be at least 1"));
  EXPECT_TRUE(contains(error_of([] { parse_shard("1-4"); }), "expected K/N"));
  EXPECT_TRUE(contains(error_of([] { parse_shard("-1/4"); }), "expected K/N"));
}

TEST(Shard, EveryJobBelongsToExactlyOneShare) {
  for (std::size_t n = 1; n <= 7; ++n) {
    for (std::size_t job = 0; job < 30; ++job) {
      int owners = 0;
      for (std::size_t k = 0; k < n; ++k) owners += Shard{k, n}.owns(job);
      EXPECT_EQ(owners, 1) << "job " << job << " of " << n << " shards";
    }
  }
}

TEST(JobFile, FieldsEscapeTabsNewlinesAndBackslashes) {
  const std::vector<std::string> f{"a\tb", "line\nbreak\r", "back\\slash", "", "plain"};
  const std::string line = join_fields(f);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_EQ(split_fields(line), f);
  EXPECT_EQ(parse_double(exact(0.1 + 0.2), "x"), 0.1 + 0.2);  // exactly, not approximately
  EXPECT_TRUE(contains(error_of([] { parse_double("1.5x", "the time"); }), "the time: '1.5x' is not a number"));
}

TEST(JobFile, RoundTripsThroughItsText) {
  const fs::path d = fresh_scratch_dir("roundtrip");
  const JobFile f = grid_file(7, Shard{1, 3});
  write_job_file(f, d / "x.tsv");
  EXPECT_FALSE(fs::exists(d / "x.tsv.partial"));
  const JobFile g = read_job_file(d / "x.tsv", "test-jobs");
  EXPECT_EQ(format_job_file(g), format_job_file(f));
  ASSERT_TRUE(g.shard.has_value());
  EXPECT_EQ(g.shard->text(), "1/3");
  EXPECT_EQ(g.rows.size(), 2u);  // jobs 1 and 4
  fs::remove_all(d);
}

TEST(JobFile, AnUnfinishedOrForeignFileIsRefusedNamingWhy) {
  const fs::path d = fresh_scratch_dir("broken");
  std::string text = format_job_file(grid_file(4, Shard{0, 2}));
  auto write = [&](const std::string& t) {
    std::ofstream(d / "f.tsv", std::ios::trunc) << t;
  };
  auto read_error = [&] { return error_of([&] { read_job_file(d / "f.tsv", "test-jobs"); }); };
  write(text.substr(0, text.rfind("# end")));  // cut before the end line: a task that died
  EXPECT_TRUE(contains(read_error(), "did not finish")) << read_error();
  write(text);
  EXPECT_EQ(read_error(), "");
  std::string other = text;
  other.replace(other.find("0\tvalue-0"), 9, "1\tvalue-1");  // job 1 is shard 1/2's
  write(other);
  EXPECT_TRUE(contains(read_error(), "does not belong to shard 0/2")) << read_error();
  write("# another-kind 1\n");
  EXPECT_TRUE(contains(read_error(), "not a 'test-jobs' job file")) << read_error();
  std::string miscounted = text;
  miscounted.replace(miscounted.find("# end 2"), 7, "# end 3");
  write(miscounted);
  EXPECT_TRUE(contains(read_error(), "counts 3 rows, the file has 2")) << read_error();
  fs::remove_all(d);
}

TEST(ShardMerge, AllShardsMergeToTheSingleRunsFile) {
  const fs::path d = fresh_scratch_dir("merge");
  write_shards(d, 11, 4);
  const JobFile merged = merge_shards(scan_shards(d, "jobs", "test-jobs"));
  EXPECT_EQ(format_job_file(merged), format_job_file(grid_file(11, std::nullopt)));
  fs::remove_all(d);
}

TEST(ShardMerge, AMissingShardIsNamedWithTheArrayToResubmit) {
  const fs::path d = fresh_scratch_dir("missing");
  write_shards(d, 11, 4);
  fs::remove(shard_file_name(d, "jobs", {2, 4}));
  const ShardScan scan = scan_shards(d, "jobs", "test-jobs");
  EXPECT_EQ(scan.missing_jobs, (std::vector<std::size_t>{2, 6, 10}));
  EXPECT_EQ(array_list(scan.missing_shards), "2");
  const std::string e = error_of([&] { merge_shards(scan); });
  EXPECT_TRUE(contains(e, "3 job(s) in no complete shard file: 2, 6, 10")) << e;
  EXPECT_TRUE(contains(e, "sbatch --array=2")) << e;
  fs::remove_all(d);
}

TEST(ShardMerge, AnUnfinishedShardCountsAsMissing) {
  const fs::path d = fresh_scratch_dir("unfinished");
  write_shards(d, 6, 3);
  const fs::path f = shard_file_name(d, "jobs", {0, 3});
  const std::string text = format_job_file(grid_file(6, Shard{0, 3}));
  std::ofstream(f, std::ios::trunc) << text.substr(0, text.rfind("# end"));
  const ShardScan scan = scan_shards(d, "jobs", "test-jobs");
  EXPECT_EQ(array_list(scan.missing_shards), "0");
  const std::string e = error_of([&] { merge_shards(scan); });
  EXPECT_TRUE(contains(e, "jobs-0-of-3.tsv")) << e;
  EXPECT_TRUE(contains(e, "did not finish")) << e;
  EXPECT_FALSE(shard_done(f, "test-jobs", "00000000000000aa", {0, 3}));
  EXPECT_TRUE(shard_done(shard_file_name(d, "jobs", {1, 3}), "test-jobs", "00000000000000aa", {1, 3}));
  EXPECT_FALSE(shard_done(shard_file_name(d, "jobs", {1, 3}), "test-jobs", "00000000000000bb", {1, 3}));
  fs::remove_all(d);
}

TEST(ShardMerge, DuplicatedJobsAndForeignGridsAreRefused) {
  const fs::path d = fresh_scratch_dir("dup");
  write_shards(d, 6, 3);
  write_job_file(grid_file(6, Shard{1, 2}), shard_file_name(d, "jobs", {1, 2}));  // a stale run with N = 2
  const std::string e = error_of([&] { merge_shards(scan_shards(d, "jobs", "test-jobs")); });
  EXPECT_TRUE(contains(e, "duplicated: job 1 in jobs-1-of-2.tsv and jobs-1-of-3.tsv")) << e;
  fs::remove(shard_file_name(d, "jobs", {1, 2}));
  write_job_file(grid_file(6, Shard{1, 3}, "00000000000000bb"), shard_file_name(d, "jobs", {1, 3}));
  const std::string g = error_of([&] { scan_shards(d, "jobs", "test-jobs"); });
  EXPECT_TRUE(contains(g, "different grids")) << g;
  fs::remove_all(d);
  fs::create_directories(d);
  EXPECT_TRUE(contains(error_of([&] { scan_shards(d, "jobs", "test-jobs"); }), "no shard files")) << d;
  fs::remove_all(d);
}

TEST(EvalGrid, CellsNestConditionSeedPolicyTrackAndRowsAreLabelled) {
  EvalGridOptions o;
  o.track_files = {fs::path(CFN_SOURCE_DIR) / "tests/tools/cfn/tracks/short-a.json",
                   fs::path(CFN_SOURCE_DIR) / "tests/tools/cfn/tracks/short-b.json"};
  o.policies = {"pid1", "pid2"};
  o.conditions = {"grass", "snow"};
  o.seeds = {1, 7};
  const EvalGrid g(o);
  ASSERT_EQ(g.cells().size(), 16u);
  const EvalCell& c = g.cells()[7];  // grass (0) · seed 7 (1) · pid2 (1) · short-b (1) = 0*8 + 1*4 + 1*2 + 1
  EXPECT_EQ(c.condition, "grass");
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.policy, 1u);
  EXPECT_EQ(c.track, 1u);
  EXPECT_EQ(c.row, 3u);
  EXPECT_EQ(g.row_label(c.row), "pid2 · grass · seed 7");
  EXPECT_EQ(g.run_name(g.cells()[15]), "short-b-pid2-snow-seed7");
  std::set<std::string> names;
  for (const auto& cell : g.cells()) names.insert(g.run_name(cell));
  EXPECT_EQ(names.size(), 16u) << "every cell writes its own flight log and plot";
  // The fingerprint follows what changes a result.
  EvalGridOptions o2 = o;
  o2.seeds = {1, 8};
  EXPECT_NE(EvalGrid(o2).fingerprint(), g.fingerprint());
  EXPECT_EQ(EvalGrid(o).fingerprint(), g.fingerprint());
  EvalGridOptions perceived = o;
  perceived.perception = true;
  EvalGridOptions filtered = perceived;
  filtered.waypoint_filter_milli = 500;
  EXPECT_NE(EvalGrid(filtered).fingerprint(), EvalGrid(perceived).fingerprint()) << "the waypoint filter changes flights";
  filtered.waypoint_filter_milli = 700;
  EXPECT_NE(EvalGrid(filtered).fingerprint(), EvalGrid(perceived).fingerprint());
  EvalGridOptions tilted = perceived;
  tilted.camera_uptilt_deg = 30.0;
  EXPECT_NE(EvalGrid(tilted).fingerprint(), EvalGrid(perceived).fingerprint()) << "the camera's tilt changes flights";
  EvalGridOptions coarser = perceived;
  coarser.camera_supersample = 2;
  EXPECT_NE(EvalGrid(coarser).fingerprint(), EvalGrid(perceived).fingerprint()) << "the camera's pixels change flights";
  coarser.camera_supersample = cfn::render::kShippedSupersample;
  EXPECT_EQ(EvalGrid(coarser).fingerprint(), EvalGrid(perceived).fingerprint()) << "the default keeps older grids' fingerprints";
  EvalGridOptions rk2 = o;
  rk2.physics = cfn::eval::PhysicsStep::Rk2Every1ms;
  EXPECT_NE(EvalGrid(rk2).fingerprint(), g.fingerprint()) << "the physics step changes flights";
  EvalGridOptions bad = o;
  bad.policies = {"pid3"};
  EXPECT_TRUE(contains(error_of([&] { EvalGrid{bad}; }), "pid3"));
}

TEST(EvalGrid, ACellRowRoundTripsExactly) {
  CellRecord r;
  r.index = 3;
  r.row_label = "cfn · seed 2";
  r.track = "short-a";
  r.seed = 2;
  r.result.gates_passed = 3;
  r.result.gates_total = 4;
  r.result.resets = 1;
  r.result.time_s = 12.345678901234567;
  r.result.on_track_fraction = 1.0 / 3.0;
  r.result.flight_log = "/shared/out/short-a-cfn-seed2.csv";
  const std::string line = format_cell(r, "/shared/out");
  EXPECT_TRUE(contains(line, "\tshort-a-cfn-seed2.csv\t")) << "paths relative to the shared folder: " << line;
  const CellRecord back = parse_cell(line, "/elsewhere");
  EXPECT_EQ(format_cell(back, "/elsewhere"), line);
  EXPECT_EQ(back.result.time_s, r.result.time_s);
  EXPECT_EQ(back.result.flight_log, fs::path("/elsewhere/short-a-cfn-seed2.csv"));
  CellRecord nl;
  nl.status = CellRecord::Status::NotLoaded;
  nl.why_not = "model\tfile absent";
  EXPECT_EQ(parse_cell(format_cell(nl, "/o"), "/o").why_not, nl.why_not);
}

TEST(LearnSweep, AxesMultiplyIntoNamedConfigurationsFirstAxisOutermost) {
  EXPECT_TRUE(contains(error_of([] { parse_axis("k2"); }), "expected NAME=V1,V2"));
  EXPECT_TRUE(contains(error_of([] { parse_axis("k2=1,,3"); }), "an empty value"));
  EXPECT_TRUE(contains(error_of([] { parse_axis("K2=1"); }), "not a cfn learn option name"));
  EXPECT_TRUE(contains(error_of([] { parse_axis("k2=1,1"); }), "twice"));
  const Sweep s({parse_axis("k1=1,30"), parse_axis("lr=1e-3,3e-4,1e-4")}, {1, 2}, "base", 0);
  EXPECT_EQ(s.configs(), 6u);
  EXPECT_EQ(s.jobs().size(), 12u);
  EXPECT_EQ(s.config_label(1), "k1=1 lr=3e-4");
  EXPECT_EQ(s.config_label(3), "k1=30 lr=1e-3");
  EXPECT_EQ(s.job_dir(s.jobs()[7]), "k1-30_lr-1e-3/seed-2");
  EXPECT_EQ(s.jobs()[7].seed, 2u);
  EXPECT_NE(Sweep({parse_axis("k1=1,30")}, {1}, "base", 0).fingerprint(),
            Sweep({parse_axis("k1=1,31")}, {1}, "base", 0).fingerprint());
  EXPECT_EQ(Sweep({}, {1}, "base", 0).config_dir(0), "base");
  EXPECT_TRUE(contains(error_of([] { Sweep({parse_axis("seed=1,2")}, {1}, "", 0); }), "--seeds"));
}

TEST(LearnSweep, TheSummaryAveragesSeedsAndMarksTheBest) {
  const Sweep s({parse_axis("k2=25,50")}, {1, 2}, "base", 0);
  JobFile f = s.job_file(std::nullopt);
  const double scores[4] = {0.5, 1.0, 1.0, 1.0};
  for (const auto& j : s.jobs()) {
    SweepResult r;
    r.index = j.index;
    r.config = s.config_label(j.config);
    r.seed = j.seed;
    r.score = scores[j.index];
    r.time_s = 10.0 + j.index;
    r.tracks = 2;
    EXPECT_EQ(format_sweep_result(parse_sweep_result(format_sweep_result(r))), format_sweep_result(r));
    f.rows[j.index] = format_sweep_result(r);
  }
  const std::string md = sweep_summary(f);
  EXPECT_TRUE(contains(md, "| k2=25 | 2 | 75.0 % | 50.0–100.0 % | 10.50 |")) << md;
  EXPECT_TRUE(contains(md, "| k2=50 | 2 | 100.0 % | 100.0–100.0 % | 12.50 |")) << md;
  EXPECT_TRUE(contains(md.substr(md.find("k2=50")), "best")) << md;
  EXPECT_FALSE(contains(md.substr(md.find("k2=25"), md.find("k2=50") - md.find("k2=25")), "best")) << md;
  f.rows.erase(3);
  EXPECT_TRUE(contains(error_of([&] { sweep_summary(f); }), "not whole"));
}

}  // namespace
