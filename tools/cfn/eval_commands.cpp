// `cfn eval`: the results table in the paper's Table 2 shape (host_sim/eval/eval_table.hpp):
// every test track × every policy (names and model files, host_sim/eval/policy.hpp), the
// reference row, and a speed-coloured trajectory PNG per track and policy on one colour scale.
#include "firmware/core/control/attitude.hpp"
#include "firmware/platform/posix/weights_file.hpp"
#include "host_sim/eval/eval_table.hpp"
#include "host_sim/eval/policy.hpp"
#include "host_sim/eval/race.hpp"
#include "host_sim/eval/reference_lap.hpp"
#include "host_sim/physics/quadrotor.hpp"
#include "host_sim/world/centerline.hpp"
#include "host_sim/world/track.hpp"
#include "tools/cfn/registry.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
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
  uint64_t seed = 1;
  bool perception = false;       // waypoints from the firmware's perception CNN, not ground truth
  std::string perception_model;  // run-time perception weights file; "" = compiled in
  std::vector<std::string> conditions{"grass"};
  std::string camera_input = "luma";  // the frame's single channel (the perception network's input)
};

double firmware_max_tilt_rad() {
  return static_cast<double>(cfn::ctl::default_attitude_config().max_angle_rad.raw()) / 65536.0;
}

void run_eval(const EvalArgs& a) {
  // The run-time perception network (--perception-model), read once for every race.
  std::unique_ptr<cfn::nn::PerceptionStorage> perception_storage;
  cfn::node::Networks networks;
  if (!a.perception_model.empty()) {
    perception_storage = std::make_unique<cfn::nn::PerceptionStorage>();
    networks.perception = &cfn::sil::load_weights_file(a.perception_model, *perception_storage);
  }
  const auto files = cfn::world::resolve_track_files(a.tracks);
  const ev::VehicleLimits limits = ev::VehicleLimits::of(cfn::physics::QuadParams{}, firmware_max_tilt_rad());
  ev::EvalTable table;
  double scale = 5.0;
  for (const auto& f : files) {
    const auto track = cfn::world::load_track(f);
    const cfn::world::Centerline c(track.points());
    const auto ref = ev::reference_race(track, c, limits);
    table.tracks.push_back(track.name);
    table.reference_time_s.push_back(ref.time_s);
    table.reference_max_speed.push_back(ref.max_speed_m_s);
    scale = std::max(scale, ref.max_speed_m_s);
  }
  scale = 5.0 * std::ceil(scale / 5.0);  // one colour scale: the fastest reference, up to 5 m/s

  const cfn::render::NetworkInput camera_input = cfn::render::parse_network_input(a.camera_input);
  // One row per policy, or per policy and condition when several conditions are given (the
  // adaptation study: the same networks flown in every camera condition).
  for (const auto& condition : a.conditions) {
    const std::string suffix = a.conditions.size() > 1 ? " · " + condition : std::string();
    for (const auto& text : a.policies) {
      ev::EvalRow row;
      std::shared_ptr<const ev::Policy> policy;
      try {
        const ev::PolicySpec spec = ev::parse_policy(text, a.cfn_calib, a.end2end_calib);
        row.policy = spec.name + suffix;
        policy = ev::Policy::load(spec);
      } catch (const ev::PolicyError& e) {
        if (row.policy.empty()) throw;  // a malformed --policy is the user's error, not a row
        row.why_not = e.what();
        std::fprintf(stderr, "cfn eval: %s\n", e.what());
        table.rows.push_back(row);
        continue;
      }
      for (std::size_t i = 0; i < files.size(); ++i) {
        ev::RaceOptions o;
        o.track_file = files[i];
        o.pilot = policy->pilot();
        o.camera = policy->needs_camera() || a.perception;
        o.perception = a.perception;
        o.condition = condition;
        o.camera_input = camera_input;
        o.out_dir = a.out;
        o.run_name = table.tracks[i] + "-" + policy->spec().name + (suffix.empty() ? "" : "-" + condition);
        o.seed = a.seed;
        o.plot_speed_scale_m_s = scale;
        ev::EvalEntry e;
        try {
          auto link = policy->firmware(networks);
          e.result = ev::run_race(o, *link);
          e.result.pilot = row.policy;
          e.flown = true;
        } catch (const std::exception& ex) {
          e.why_not = ex.what();
          std::fprintf(stderr, "cfn eval: %s on %s: %s\n", row.policy.c_str(), table.tracks[i].c_str(), ex.what());
        }
        row.tracks.push_back(e);
      }
      table.rows.push_back(row);
    }
  }

  std::string md = ev::eval_markdown(table);
  char note[256];
  std::snprintf(note, sizeof note,
                "\nCells: score · time · resets. Trajectory plots: %s/<track>-<policy>.png, speed colour scale 0–%.0f m/s "
                "for all of them.\n",
                a.out.c_str(), scale);
  md += note;
  if (a.compare.size() == 2) {
    const ev::EvalRow* ra = nullptr;
    const ev::EvalRow* rb = nullptr;
    for (const auto& r : table.rows) {
      if (r.policy == a.compare[0]) ra = &r;
      if (r.policy == a.compare[1]) rb = &r;
    }
    if (!ra || !rb || !ra->why_not.empty() || !rb->why_not.empty()) {
      md += "\nComparison " + a.compare[0] + " vs " + a.compare[1] + ": not available (both policies must have flown).\n";
    } else {
      md += "\n| track | " + a.compare[0] + " | " + a.compare[1] +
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
  std::printf("%s", md.c_str());
  if (!a.markdown.empty()) {
    std::ofstream out(a.markdown);
    if (!out || !(out << md)) throw std::runtime_error(a.markdown + ": cannot write the table");
  }
}

void register_eval(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  auto* eval = app.add_subcommand("eval", "the results table: every track × policy, the reference row, the plots");
  eval->add_option("--tracks", args->tracks, "track file or folder of track files")->capture_default_str();
  eval->add_option("--policy", args->policies,
                   "policies: pid1, pid2, cfn*=FILE (int8), cfn-float=FILE, end2end=FILE")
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
  eval->add_option("--seed", args->seed, "race seed")->capture_default_str();
  eval->add_flag("--perception", args->perception,
                 "every policy flies on the firmware's perception CNN (camera frames -> waypoints), not ground truth");
  eval->add_option("--perception-model", args->perception_model,
                   "with --perception: this run-time perception weights file (cfn export --blob-out), not the compiled-in one");
  eval->add_option("--camera-input", args->camera_input,
                   "the camera frame's single channel, luma or red (must match the perception network's training)")
      ->capture_default_str();
  eval->add_option("--condition,--conditions", args->conditions,
                   "camera condition(s), comma-separated (grass, snow, mud, ...): several give a row per policy and condition")
      ->delimiter(',')->capture_default_str();
  eval->callback([args] { run_eval(*args); });
}

const cfn::cli::Registrar registrar{&register_eval};

}  // namespace
