// `cfn eval`: the results table in the paper's Table 2 shape (host_sim/eval/eval_table.hpp):
// every test track × every policy (names and model files, host_sim/eval/policy.hpp), the
// reference row, and a speed-coloured trajectory PNG per track and policy on one colour scale.
// The grid's cells are independent jobs (host_sim/eval/eval_grid.hpp): --plan lists them,
// --shard K/N flies one share into <out>/cells-K-of-N.tsv, `cfn eval merge` joins the shares
// into <out>/cells.tsv and the same table a single run prints (docs/cluster.md).
#include "firmware/core/control/attitude.hpp"
#include "firmware/platform/posix/weights_file.hpp"
#include "host_sim/eval/eval_grid.hpp"
#include "host_sim/eval/eval_table.hpp"
#include "host_sim/eval/gate_attempts.hpp"
#include "host_sim/eval/policy.hpp"
#include "host_sim/eval/race.hpp"
#include "host_sim/eval/reference_lap.hpp"
#include "host_sim/learn/perception_network.hpp"
#include "host_sim/physics/quadrotor.hpp"
#include "host_sim/world/centerline.hpp"
#include "host_sim/world/track.hpp"
#include "tools/cfn/camera_option.hpp"
#include "tools/cfn/physics_option.hpp"
#include "tools/cfn/registry.hpp"
#include "firmware/platform/posix/waypoint_filter_option.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
namespace ev = cfn::eval;

struct EvalArgs {
  std::string tracks = "host_sim/tracks/test";
  std::vector<std::string> policies{"pid1", "pid2", "cfn-no-buffer=data/cfn_no_buffer.cfnm", "cfn=data/cfn.cfnm",
                                    "end2end=data/end2end.cfnm"};
  std::string cfn_calib = "data/cfn_calib.txt";
  std::string end2end_calib = "data/end2end_calib.ds";
  std::string out = "out/eval";
  std::string markdown;
  std::vector<std::string> compare;
  bool seed_groups = false;
  std::vector<std::string> seed_pairs;  // "A:B"
  std::vector<uint64_t> seeds{1};
  bool plan = false;
  std::string shard;             // "K/N"; "" = the whole grid
  bool resume = false;           // with shard: nothing to do when its file is whole already
  bool perception = false;       // waypoints from the firmware's perception CNN, not ground truth
  std::string perception_model;  // run-time perception weights file; "" = compiled in
  double waypoint_filter = cfn::sil::default_waypoint_filter_gain();  // 0 = off
  std::vector<std::string> conditions{"grass"};
  // The frame's single channel (the perception network's input).
  std::string camera_input = cfn::render::network_input_name(cfn::render::kShippedPerceptionInput);
  double camera_uptilt_deg = cfn::render::kShippedCameraUptiltDeg;
  int camera_supersample = cfn::render::kShippedSupersample;
  cfn::eval::PhysicsStep physics = cfn::eval::kDefaultPhysics;
  double waypoint_noise_m = 0.0, waypoint_noise_s = 0.0;  // on ground-truth waypoints; 0 = off
  std::vector<double> waypoint_gain{1.0, 1.0, 1.0}, waypoint_offset{0.0, 0.0, 0.0};  // per body axis x, y, z
  double waypoint_bearing_gain = 1.0;  // on ground-truth waypoints; 1 = off
  std::string truth_when = "never";  // with --perception: eval::parse_truth_frames
  std::string host_perception, host_perception_arch = "spec";  // a float network on the host
};

double firmware_max_tilt_rad() {
  return static_cast<double>(cfn::ctl::default_attitude_config().max_angle_rad.raw()) / 65536.0;
}

// The table's words after its rows, and the --compare section: the same for a single run and
// for a merge of shards, both built from the whole cells file.
std::string eval_report(const ev::EvalTable& table, const std::string& out, double scale,
                        const std::vector<std::string>& compare, bool seed_groups,
                        const std::vector<std::pair<std::string, std::string>>& seed_pairs) {
  std::string md = ev::eval_markdown(table);
  ev::write_trajectory_sheet(table, fs::path(out) / "trajectories.png");
  char note[320];
  std::snprintf(note, sizeof note,
                "\nCells: score · time · resets. Trajectory plots: %s/<track>-<policy>.png, speed colour scale 0–%.0f m/s "
                "for all of them.\nAll of them on one sheet: %s/trajectories.png.\n",
                out.c_str(), scale, out.c_str());
  md += note;
  if (seed_groups || !seed_pairs.empty()) {
    const std::string groups = ev::seed_group_markdown(table, seed_pairs);
    md += groups.empty() ? "\nSeed groups: none (no policy has rows NAME-s<N> or NAME · seed <N> for two seeds).\n"
                         : "\nBy seed group (rows NAME-s<N> or NAME · seed <N>; scores are each seed's average over the tracks):\n\n" + groups;
  }
  if (compare.size() == 2) {
    const ev::EvalRow* ra = nullptr;
    const ev::EvalRow* rb = nullptr;
    for (const auto& r : table.rows) {
      if (r.policy == compare[0]) ra = &r;
      if (r.policy == compare[1]) rb = &r;
    }
    if (!ra || !rb || !ra->why_not.empty() || !rb->why_not.empty()) {
      md += "\nComparison " + compare[0] + " vs " + compare[1] + ": not available (both policies must have flown).\n";
    } else {
      md += "\n| track | " + compare[0] + " | " + compare[1] +
            " | position difference at equal time: RMS (m) | max (m) | over (s) | > 1 m apart from (s) |\n"
            "|---|---|---|---|---|---|---|\n";
      for (std::size_t i = 0; i < table.tracks.size(); ++i) {
        const auto& ea = ra->tracks[i];
        const auto& eb = rb->tracks[i];
        if (!ea.flown || !eb.flown) continue;
        const auto d = ev::trajectory_deviation(ea.result.flight_log, eb.result.flight_log);
        char line[256];
        char apart[32] = "never";
        if (d.apart_1m_s >= 0) std::snprintf(apart, sizeof apart, "%.2f", d.apart_1m_s);
        std::snprintf(line, sizeof line, "| %s | %.0f %% · %.2f s · %d | %.0f %% · %.2f s · %d | %.2f | %.2f | %.1f | %s |\n",
                      table.tracks[i].c_str(), 100 * ea.result.score(), ea.result.time_s, ea.result.resets,
                      100 * eb.result.score(), eb.result.time_s, eb.result.resets, d.rms_m, d.max_m, d.common_s, apart);
        md += line;
      }
    }
  }
  return md;
}

// --seed-pair A:B[,C:D...]: two seed groups to compare seed by seed.
std::vector<std::pair<std::string, std::string>> parse_seed_pairs(const std::vector<std::string>& texts) {
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const auto& t : texts) {
    const std::size_t colon = t.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == t.size() || t.find(':', colon + 1) != std::string::npos) {
      throw std::runtime_error("--seed-pair '" + t + "': expected A:B, two seed group names (rows A-s<N> and B-s<N>)");
    }
    pairs.emplace_back(t.substr(0, colon), t.substr(colon + 1));
  }
  return pairs;
}

void print_report(const std::string& md, const std::string& markdown) {
  std::printf("%s", md.c_str());
  std::fflush(stdout);
  if (!markdown.empty()) {
    std::ofstream out(markdown);
    if (!out || !(out << md)) throw std::runtime_error(markdown + ": cannot write the table");
  }
}

// The grid: conditions × seeds × policies × tracks (host_sim/eval/eval_grid.hpp). A single run
// flies every cell, writes <out>/cells.tsv and prints the table; --shard K/N flies its share and
// writes <out>/cells-K-of-N.tsv (merged by `cfn eval merge`); --plan prints the job list.
void run_eval(const EvalArgs& a) {
  ev::EvalGridOptions g;
  g.track_files = cfn::world::resolve_track_files(a.tracks);
  g.policies = a.policies;
  g.cfn_calib = a.cfn_calib;
  g.end2end_calib = a.end2end_calib;
  g.conditions = a.conditions;
  g.seeds = a.seeds;
  g.perception = a.perception;
  g.perception_model = a.perception_model;
  g.waypoint_filter_milli = cfn::sil::waypoint_filter_milli(a.waypoint_filter, a.perception);
  g.camera_input = a.camera_input;
  g.camera_uptilt_deg = a.camera_uptilt_deg;
  g.camera_supersample = a.camera_supersample;
  g.physics = a.physics;
  g.waypoint_noise.sigma_m = a.waypoint_noise_m;
  g.waypoint_noise.correlation_s = a.waypoint_noise_s;
  g.waypoint_noise.gain = Eigen::Vector3d(a.waypoint_gain[0], a.waypoint_gain[1], a.waypoint_gain[2]);
  g.waypoint_noise.offset_m = Eigen::Vector3d(a.waypoint_offset[0], a.waypoint_offset[1], a.waypoint_offset[2]);
  g.waypoint_noise.bearing_gain = a.waypoint_bearing_gain;
  g.truth_frames = ev::parse_truth_frames(a.truth_when);
  if (g.truth_frames.on() && !a.perception)
    throw std::runtime_error("--truth-when chooses frames of a perception flight: it needs --perception");
  if (g.waypoint_noise.on() && a.perception)
    throw std::runtime_error("--waypoint-noise, --waypoint-gain, --waypoint-offset and --waypoint-bearing-gain change ground-truth waypoints: "
                             "they cannot be combined with --perception");
  g.host_perception_model = a.host_perception;
  g.host_perception_arch = a.host_perception_arch;
  if (!a.host_perception.empty() && (a.perception || g.waypoint_noise.on() || g.truth_frames.on()))
    throw std::runtime_error("--host-perception flies its own network's waypoints: it cannot be combined with --perception, "
                             "--truth-when or the --waypoint-* changes of ground truth");
  if (a.host_perception.empty() && a.host_perception_arch != "spec")
    throw std::runtime_error("--host-perception-arch belongs to --host-perception");
  if (!a.host_perception.empty()) {  // a wrong name or file fails before any race
    const cfn::learn::PerceptionArchitecture arch = cfn::learn::perception_architecture(a.host_perception_arch);
    cfn::learn::PerceptionNetwork::load(a.host_perception, arch);
  }
  g.limits = ev::VehicleLimits::of(cfn::physics::QuadParams{}, firmware_max_tilt_rad());
  cfn::render::parse_network_input(a.camera_input);  // a wrong --camera-input fails before any race
  const auto seed_pairs = parse_seed_pairs(a.seed_pairs);  // so does a malformed --seed-pair
  const ev::EvalGrid grid(g);
  const std::optional<ev::Shard> shard =
      a.shard.empty() ? std::nullopt : std::optional<ev::Shard>(ev::parse_shard(a.shard));
  if (a.plan) {
    std::printf("%s", grid.plan(shard).c_str());
    return;
  }

  if (a.resume && !shard) throw std::runtime_error("--resume belongs to --shard K/N");
  if (shard && !a.plan && (!a.markdown.empty() || !a.compare.empty() || a.seed_groups || !a.seed_pairs.empty())) {
    throw std::runtime_error("--markdown, --compare, --seed-groups and --seed-pair belong to the whole table: give them to `cfn eval merge`");
  }
  if (shard && a.resume) {
    const fs::path file = ev::shard_file_name(a.out, ev::kEvalCellsStem, *shard);
    if (ev::shard_done(file, ev::kEvalCellsKind, grid.fingerprint(), *shard)) {
      std::printf("shard %s: %s is whole for this grid already: nothing to fly\n", shard->text().c_str(),
                  file.string().c_str());
      return;
    }
  }
  // The run-time perception network (--perception-model), read once for every race.
  std::unique_ptr<cfn::nn::PerceptionStorage> perception_storage;
  cfn::node::Networks networks;
  if (!a.perception_model.empty()) {
    perception_storage = std::make_unique<cfn::nn::PerceptionStorage>();
    networks.perception = &cfn::sil::load_weights_file(a.perception_model, *perception_storage);
  }
  networks.perception_filter = cfn::sil::waypoint_filter_config(g.waypoint_filter_milli);
  ev::CellRunner runner(grid, a.out, networks);
  ev::JobFile cells = grid.job_file(shard);
  std::size_t share = 0, done = 0;
  for (const auto& c : grid.cells()) share += !shard || shard->owns(c.index);
  for (const auto& c : grid.cells()) {
    if (shard && !shard->owns(c.index)) continue;
    const ev::CellRecord r = runner.run(c);
    cells.rows[c.index] = ev::format_cell(r, a.out);
    ++done;
    if (shard) {  // a task's log: one line per cell
      std::printf("shard %s: cell %zu (%zu/%zu) %s on %s: %s\n", shard->text().c_str(), c.index, done, share,
                  r.row_label.c_str(), r.track.c_str(),
                  r.status == ev::CellRecord::Status::Flown ? ev::result_row(r.result).c_str() : r.why_not.c_str());
      std::fflush(stdout);
    }
  }
  if (shard) {
    const fs::path file = ev::shard_file_name(a.out, ev::kEvalCellsStem, *shard);
    ev::write_job_file(cells, file);
    std::printf("shard %s: wrote %s (%zu of %zu cells)\n", shard->text().c_str(), file.string().c_str(), done,
                grid.cells().size());
    return;
  }
  ev::write_job_file(cells, fs::path(a.out) / (std::string(ev::kEvalCellsStem) + ".tsv"));
  print_report(eval_report(ev::eval_table_of(cells, a.out), a.out, ev::plot_scale_of(cells), a.compare, a.seed_groups, seed_pairs), a.markdown);
}

struct MergeArgs {
  std::string dir = "out/eval";
  std::string markdown;
  std::vector<std::string> compare;
  bool seed_groups = false;
  std::vector<std::string> seed_pairs;  // "A:B"
  bool missing = false;
};

// `cfn eval merge DIR`: the shard files in DIR joined into DIR/cells.tsv and the table, refused
// with every reason at once when a shard is missing or unfinished or a cell is in two files.
void run_merge(const MergeArgs& m) {
  const ev::ShardScan scan = ev::scan_shards(m.dir, ev::kEvalCellsStem, ev::kEvalCellsKind);
  if (m.missing) {  // for `sbatch --array=$(cfn eval merge DIR --missing)`; empty when all are there
    std::printf("%s\n", ev::array_list(scan.missing_shards).c_str());
    return;
  }
  const ev::JobFile merged = ev::merge_shards(scan);
  ev::write_job_file(merged, fs::path(m.dir) / (std::string(ev::kEvalCellsStem) + ".tsv"));
  print_report(eval_report(ev::eval_table_of(merged, m.dir), m.dir, ev::plot_scale_of(merged), m.compare, m.seed_groups, parse_seed_pairs(m.seed_pairs)), m.markdown);
}

// `cfn eval attempts DIR`: every flown cell's gate attempts (host_sim/eval/gate_attempts.hpp)
// summed per policy and track family, as a markdown table on stdout (and in --markdown FILE).
void run_attempts(const std::string& dir, const std::string& markdown) {
  const ev::JobFile cells = ev::read_job_file(fs::path(dir) / (std::string(ev::kEvalCellsStem) + ".tsv"), ev::kEvalCellsKind);
  std::vector<std::pair<std::string, std::string>> keys;  // (policy, family), first seen first
  std::vector<ev::GateAttempts> sums;
  std::vector<int> flown;
  for (const auto& [job, line] : cells.rows) {
    const ev::CellRecord r = ev::parse_cell(line, dir);
    if (r.status != ev::CellRecord::Status::Flown) continue;
    const std::pair<std::string, std::string> key{r.row_label, ev::track_family(r.track)};
    std::size_t k = 0;
    while (k < keys.size() && keys[k] != key) ++k;
    if (k == keys.size()) {
      keys.push_back(key);
      sums.emplace_back();
      flown.push_back(0);
    }
    sums[k] += ev::count_gate_attempts(r.result.flight_log);
    ++flown[k];
  }
  if (keys.empty()) throw std::runtime_error(dir + ": no flown cell");
  auto share = [](const ev::GateAttempts::Count& c) {
    char s[48];
    if (c.attempts == 0) return std::string("0, —");
    std::snprintf(s, sizeof s, "%d, %.1f %%", c.attempts, 100.0 * c.passed / c.attempts);
    return std::string(s);
  };
  std::string out =
      "| policy | tracks | races | from the start: attempts, passed | after a pass (in flight) | after a reset (restarts) |\n"
      "|---|---|---|---|---|---|\n";
  for (std::size_t k = 0; k < keys.size(); ++k) {
    out += "| " + keys[k].first + " | " + keys[k].second + " | " + std::to_string(flown[k]) + " | " +
           share(sums[k].after_start) + " | " + share(sums[k].after_pass) + " | " + share(sums[k].after_reset) + " |\n";
  }
  std::fputs(out.c_str(), stdout);
  if (!markdown.empty()) {
    std::ofstream f(markdown, std::ios::binary);
    f << out;
    if (!f.flush()) throw std::runtime_error(markdown + ": cannot write the table");
  }
}

// --seed-groups and --seed-pair, the same on `cfn eval` and `cfn eval merge`.
void add_seed_group_options(CLI::App& c, bool& groups, std::vector<std::string>& pairs) {
  c.add_flag("--seed-groups", groups,
             "also summarise rows NAME-s<N> / NAME · seed <N> across their seeds (mean, sd, min, max)");
  c.add_option("--seed-pair", pairs,
               "A:B (comma-separated for more): seed groups A and B compared seed by seed (score A - B per seed)")
      ->delimiter(',');
}

void register_eval(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  auto* eval = app.add_subcommand("eval", "the results table: every track × policy, the reference row, the plots");
  eval->add_option("--tracks", args->tracks, "track file or folder, or a comma-separated list of them")->capture_default_str();
  eval->add_option("--policy", args->policies,
                   "policies: pid1, pid2, pid1*=GAINS / pid2*=GAINS (a retuned pilot), cfn*=FILE (int8), cfn-float=FILE, end2end=FILE")
      ->delimiter(',')
      ->capture_default_str();
  eval->add_option("--cfn-calib", args->cfn_calib, "CFN calibration inputs for the int8 CFN policies")
      ->capture_default_str();
  eval->add_option("--end2end-calib", args->end2end_calib, "End2End calibration rows (cfn end2end record --calib-out)")
      ->capture_default_str();
  eval->add_option("--out", args->out, "folder for flight logs and plots")->capture_default_str();
  eval->add_option("--markdown", args->markdown, "also write the table to this file");
  eval->add_option("--compare", args->compare, "two policies: their per-track trajectory difference")
      ->delimiter(',')
      ->expected(2);
  add_seed_group_options(*eval, args->seed_groups, args->seed_pairs);
  eval->add_option("--seed,--seeds", args->seeds, "race seed(s), comma-separated: several give a row per policy and seed")
      ->delimiter(',')
      ->capture_default_str();
  eval->add_flag("--plan", args->plan, "print the grid's job list (of --shard's share when given) and fly nothing");
  eval->add_option("--shard", args->shard,
                   "K/N: fly only the cells i with i mod N = K (K from 0) and write <out>/cells-K-of-N.tsv");
  eval->add_flag("--perception", args->perception,
                 "every policy flies on the firmware's perception CNN (camera frames -> waypoints), not ground truth");
  eval->add_option("--perception-model", args->perception_model,
                   "with --perception: this run-time perception weights file (cfn export --blob-out), not the compiled-in one");
  cfn::sil::add_waypoint_filter_option(*eval, args->waypoint_filter);
  eval->add_option("--waypoint-noise", args->waypoint_noise_m,
                   "on ground-truth waypoints: add Gaussian error of this standard deviation (m, per body axis and "
                   "waypoint, redrawn at each 60 Hz camera tick) to measure a pilot's tolerance; 0 = off")
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--waypoint-noise-time", args->waypoint_noise_s,
                   "with --waypoint-noise: the error's correlation time (s, a first-order Gauss-Markov process); "
                   "0 = independent at every tick")
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--waypoint-gain", args->waypoint_gain,
                   "on ground-truth waypoints: scale every waypoint's body x, y, z by these (comma-separated; "
                   "cfn perception-error --detail's gains)")
      ->delimiter(',')->expected(3)->capture_default_str();
  eval->add_option("--waypoint-offset", args->waypoint_offset,
                   "on ground-truth waypoints: add this body-frame offset x, y, z (m, comma-separated) to every waypoint")
      ->delimiter(',')->expected(3)->capture_default_str();
  eval->add_option("--waypoint-bearing-gain", args->waypoint_bearing_gain,
                   "on ground-truth waypoints: turn each waypoint about body z so that its bearing is this times the "
                   "true one (below 1: every turn read as gentler, more the sharper it is); 1 = off")
      ->capture_default_str();
  eval->add_option("--truth-when", args->truth_when,
                   "with --perception, a diagnostic: the camera frames flown on ground-truth waypoints instead of the "
                   "network's: never, out-of-view (a true waypoint outside the image), out-of-view:N (waypoint N), random:P (each frame with "
                   "probability P, the control) or after-reset:S (the frames less than S seconds after a reset at a missed gate); "
                   "each flight log ends with the count")
      ->capture_default_str();
  eval->add_option("--host-perception", args->host_perception,
                   "a diagnostic: every policy flies on this float perception network (a cfn train .cfnm file) run on "
                   "the host on each camera frame, its waypoints sent in place of the true ones; not the firmware's "
                   "int8 network (that is --perception)");
  eval->add_option("--host-perception-arch", args->host_perception_arch,
                   "with --host-perception: the file's architecture, spec (the firmware's), wide-trunk or attitude")
      ->capture_default_str();
  cfn::cli::add_camera_uptilt_option(*eval, args->camera_uptilt_deg);
  cfn::cli::add_camera_supersample_option(*eval, args->camera_supersample);
  cfn::cli::add_physics_option(*eval, args->physics);
  eval->add_option("--camera-input", args->camera_input,
                   "the camera frame's single channel, luma or red (must match the perception network's training)")
      ->capture_default_str();
  eval->add_option("--condition,--conditions", args->conditions,
                   "camera condition(s), comma-separated (grass, snow, mud, ...): several give a row per policy and condition")
      ->delimiter(',')->capture_default_str();
  eval->add_flag("--resume", args->resume, "with --shard: do nothing when the shard's file is whole for this grid already");
  auto margs = std::make_shared<MergeArgs>();
  auto* merge = eval->add_subcommand("merge", "join the shard files of a folder into its cells.tsv and the table");
  merge->add_option("dir", margs->dir, "the folder the shards wrote (their --out)")->capture_default_str();
  merge->add_option("--markdown", margs->markdown, "also write the table to this file");
  merge->add_option("--compare", margs->compare, "two policies: their per-track trajectory difference")
      ->delimiter(',')
      ->expected(2);
  add_seed_group_options(*merge, margs->seed_groups, margs->seed_pairs);
  merge->add_flag("--missing", margs->missing,
                  "print only the shards to re-run (comma-separated K, for sbatch --array), empty when none");
  merge->callback([margs] { run_merge(*margs); });
  auto attempts_dir = std::make_shared<std::string>(), attempts_markdown = std::make_shared<std::string>();
  auto* attempts = eval->add_subcommand(
      "attempts", "gate attempts of a merged eval's flights, by what came before them (the start, a pass, a reset), "
                  "per policy and track family");
  attempts->add_option("dir", *attempts_dir, "the eval's folder (its cells.tsv and flight logs)")->required();
  attempts->add_option("--markdown", *attempts_markdown, "also write the table to this file");
  attempts->callback([attempts_dir, attempts_markdown] { run_attempts(*attempts_dir, *attempts_markdown); });
  eval->callback([args, merge, attempts] {
    if (!merge->parsed() && !attempts->parsed()) run_eval(*args);
  });
}

const cfn::cli::Registrar registrar{&register_eval};

}  // namespace
