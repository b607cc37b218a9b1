// `cfn race`: fly one track (or every track in a folder) with a pilot, print the score rows.
// `cfn eval`: the standard table, every test track × both PID pilots.
#include "host_sim/bridge/bus_link.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/race.hpp"
#include "firmware/platform/posix/weights_file.hpp"
#include "host_sim/world/track.hpp"
#include "tools/cfn/registry.hpp"

#include <algorithm>
#include <cstdio>
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct RaceArgs {
  std::string track = "host_sim/tracks/test/test-01-oval.json";
  std::vector<std::string> pilots{"pid1"};
  std::string condition = "grass";
  std::string out = "out";
  bool camera = false;
  bool perception = false;
  uint64_t seed = 1;
  bool sil = false;          // start fc_sil as a child process and fly over the bus
  bool sil_connect = false;  // fly over the bus with an fc_sil that is already running
  std::string can = "udp://239.74.163.2:43113";
  std::string fc_sil;        // path of fc_sil (default: next to cfn)
  int answer_timeout_ms = 2000;
  std::string perception_model;  // run-time weights files (cfn export --blob-out); "" = compiled in
  std::string cfn_model;
};

// The run-time networks of --perception-model / --cfn-model, read once per command.
struct RuntimeNetworks {
  std::unique_ptr<cfn::nn::PerceptionStorage> perception;
  std::unique_ptr<cfn::nn::CfnStorage> cfn;
  cfn::node::Networks view;
};

RuntimeNetworks load_networks(const RaceArgs& a) {
  RuntimeNetworks n;
  if (!a.perception_model.empty()) {
    n.perception = std::make_unique<cfn::nn::PerceptionStorage>();
    n.view.perception = &cfn::sil::load_weights_file(a.perception_model, *n.perception);
  }
  if (!a.cfn_model.empty()) {
    n.cfn = std::make_unique<cfn::nn::CfnStorage>();
    n.view.cfn = &cfn::sil::load_weights_file(a.cfn_model, *n.cfn);
  }
  return n;
}

// The flight controller of one race: in-process, or over the bus (with its own fc_sil child).
struct Firmware {
  std::unique_ptr<cfn::bridge::FcSilProcess> process;
  std::unique_ptr<cfn::bridge::FcLink> link;
};

Firmware open_firmware(const RaceArgs& a, const RuntimeNetworks& networks) {
  Firmware fw;
  if (!a.sil && !a.sil_connect) {
    fw.link = std::make_unique<cfn::bridge::InProcessLink>(cfn::fc::Config{}, networks.view);
    return fw;
  }
  auto bus = cfn::transport::open_bus(a.can);  // before the child starts: no frame is missed
  if (a.sil) {
    const fs::path exe = a.fc_sil.empty() ? cfn::bridge::find_fc_sil_next_to_self() : fs::path(a.fc_sil);
    std::vector<std::string> extra;
    if (!a.perception_model.empty()) extra.insert(extra.end(), {"--perception-model", a.perception_model});
    if (!a.cfn_model.empty()) extra.insert(extra.end(), {"--cfn-model", a.cfn_model});
    fw.process = std::make_unique<cfn::bridge::FcSilProcess>(exe, a.can, extra);
  }
  cfn::bridge::BusLinkOptions o;
  o.answer_timeout = std::chrono::milliseconds(a.answer_timeout_ms);
  fw.link = std::make_unique<cfn::bridge::BusLink>(std::move(bus), o);
  return fw;
}

int fly(const RaceArgs& a, bool print_outputs) {
  const RuntimeNetworks networks = load_networks(a);
  std::printf("%s\n", cfn::eval::result_header().c_str());
  std::fflush(stdout);
  std::vector<cfn::eval::RaceResult> results;
  for (const auto& file : cfn::world::resolve_track_files(a.track)) {
    for (const auto& pilot : a.pilots) {
      cfn::eval::RaceOptions o;
      o.track_file = file;
      o.pilot = pilot;
      o.condition = a.condition;
      o.camera = a.camera;
      o.perception = a.perception;
      o.out_dir = a.out;
      o.seed = a.seed;
      Firmware fw = open_firmware(a, networks);
      const auto r = cfn::eval::run_race(o, *fw.link);
      std::printf("%s\n", cfn::eval::result_row(r).c_str());
      std::fflush(stdout);
      results.push_back(r);
    }
  }
  if (print_outputs) {
    for (const auto& r : results) {
      std::printf("\n%s with %s: %d crash(es), mean speed %.1f m/s, max %.1f m/s, on track %.0f %% of the time, %.0fx real time\n",
                  r.track.c_str(), r.pilot.c_str(), r.crashes, r.mean_speed_m_s, r.max_speed_m_s,
                  100.0 * r.on_track_fraction, r.wall_s > 0 ? r.time_s / r.wall_s : 0.0);
      std::printf("  flight log: %s\n  trajectory: %s\n", r.flight_log.c_str(), r.plot.c_str());
      if (a.sil || a.sil_connect) {
        fs::path bus_log = r.flight_log;
        std::printf("  bus recording: %s (cfn can replay it)\n", bus_log.replace_extension(".candump.log").c_str());
      }
    }
  }
  return 0;
}

void register_race(CLI::App& app) {
  auto args = std::make_shared<RaceArgs>();
  auto* race = app.add_subcommand("race", "fly a race: firmware core + simulator, judged by the referee");
  race->add_option("--track", args->track, "track file, or a folder of track files")->capture_default_str();
  race->add_option("--pilot", args->pilots, "pilot(s): pid1, pid2, cfn")->delimiter(',')->capture_default_str();
  race->add_option("--condition", args->condition, "camera condition (with --camera)")->capture_default_str();
  race->add_flag("--camera", args->camera, "render the onboard camera at 60 Hz during the race");
  race->add_flag("--perception", args->perception,
                 "fly on the firmware's perception CNN (camera frames -> waypoints), not ground truth");
  race->add_option("--out", args->out, "folder for flight logs and plots")->capture_default_str();
  race->add_option("--seed", args->seed, "seed for everything random")->capture_default_str();
  race->add_flag("--sil", args->sil, "fly over the CAN bus with fc_sil started as a child process");
  race->add_flag("--sil-connect", args->sil_connect, "fly over the CAN bus with an fc_sil already running")
      ->excludes("--sil");
  race->add_option("--can", args->can, "bus for --sil / --sil-connect")->capture_default_str();
  race->add_option("--fc-sil", args->fc_sil, "fc_sil executable for --sil (default: next to cfn)");
  race->add_option("--answer-timeout-ms", args->answer_timeout_ms, "wall time fc_sil has to answer a step")
      ->capture_default_str()->check(CLI::Range(1, 600000));
  race->add_option("--perception-model", args->perception_model,
                   "fly this run-time perception weights file (cfn export --blob-out), not the compiled-in one");
  race->add_option("--cfn-model", args->cfn_model, "fly this run-time CFN weights file");
  race->callback([args] { fly(*args, true); });

  auto eargs = std::make_shared<RaceArgs>();
  eargs->track = "host_sim/tracks/test";
  eargs->pilots = {"pid1", "pid2"};
  eargs->out = "out/eval";
  auto* eval = app.add_subcommand("eval", "every test track × both PID pilots: the result table");
  eval->add_option("--tracks", eargs->track, "folder of track files")->capture_default_str();
  eval->add_option("--pilot", eargs->pilots, "pilots")->delimiter(',')->capture_default_str();
  eval->add_option("--out", eargs->out, "folder for flight logs and plots")->capture_default_str();
  eval->add_flag("--perception", eargs->perception, "fly on the perception CNN's waypoints (camera on)");
  eval->add_option("--condition", eargs->condition, "camera condition")->capture_default_str();
  eval->add_option("--perception-model", eargs->perception_model, "run-time perception weights file");
  eval->add_option("--cfn-model", eargs->cfn_model, "run-time CFN weights file");
  eval->callback([eargs] { fly(*eargs, false); });
}

const cfn::cli::Registrar registrar{&register_race};

}  // namespace
