// `cfn race`: fly one track (or every track in a folder) with a pilot, print the score rows.
// (`cfn eval`, the results table, is in eval_commands.cpp.)
#include "host_sim/bridge/bus_link.hpp"
#include "host_sim/bridge/fault_injection.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/race.hpp"
#include "firmware/platform/posix/weights_file.hpp"
#include "firmware/platform/posix/waypoint_filter_option.hpp"
#include "host_sim/world/track.hpp"
#include "tools/cfn/camera_option.hpp"
#include "tools/cfn/physics_option.hpp"
#include "tools/cfn/registry.hpp"

#include <algorithm>
#include <cstdio>
#include <chrono>
#include <filesystem>
#include <memory>
#include <stdexcept>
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
  int answer_timeout_ms = 60000;
  std::string inject;        // faults, e.g. "imu-loss@3,camera-loss@5" (bridge::parse_faults)
  double time_limit_s = 600.0;
  std::string perception_model;  // run-time weights files (cfn export --blob-out); "" = compiled in
  std::string cfn_model;
  double waypoint_filter = cfn::sil::default_waypoint_filter_gain();  // 0 = off
  cfn::eval::PhysicsStep physics = cfn::eval::kDefaultPhysics;
  int camera_supersample = cfn::render::kShippedSupersample;
};

// The run-time networks of --perception-model / --cfn-model, read once per command.
struct RuntimeNetworks {
  std::unique_ptr<cfn::nn::PerceptionStorage> perception;
  std::unique_ptr<cfn::nn::CfnStorage> cfn;
  cfn::node::Networks view;
};

RuntimeNetworks load_networks(const RaceArgs& a) {
  RuntimeNetworks n;
  n.view.perception_filter = cfn::sil::waypoint_filter_of(a.waypoint_filter, a.perception);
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

// `recording`: where fc_sil (--sil) writes the firmware end's candump recording.
Firmware open_firmware(const RaceArgs& a, const fs::path& recording, const RuntimeNetworks& networks) {
  Firmware fw;
  if (!a.sil && !a.sil_connect) {
    fw.link = std::make_unique<cfn::bridge::InProcessLink>(cfn::fc::Config{}, networks.view);
    return fw;
  }
  auto bus = cfn::transport::open_bus(a.can);  // before the child starts: no frame is missed
  if (a.sil) {
    const fs::path exe = a.fc_sil.empty() ? cfn::bridge::find_fc_sil_next_to_self() : fs::path(a.fc_sil);
    fs::create_directories(recording.parent_path());
    std::vector<std::string> extra{"--record", recording.string()};
    if (!a.perception_model.empty()) extra.insert(extra.end(), {"--perception-model", a.perception_model});
    if (!a.cfn_model.empty()) extra.insert(extra.end(), {"--cfn-model", a.cfn_model});
    if (a.waypoint_filter != cfn::sil::default_waypoint_filter_gain())
      extra.insert(extra.end(), {"--waypoint-filter", std::to_string(a.waypoint_filter)});
    fw.process = std::make_unique<cfn::bridge::FcSilProcess>(exe, a.can, extra);
  }
  cfn::bridge::BusLinkOptions o;
  o.record_host_end = !a.sil;  // fc_sil records its own end, the one that replays exactly
  o.answer_timeout = std::chrono::milliseconds(a.answer_timeout_ms);
  if (fw.process) {
    cfn::bridge::FcSilProcess* child = fw.process.get();  // outlives the link (declared first)
    o.peer_exited = [child] { return child->exited(); };
  }
  fw.link = std::make_unique<cfn::bridge::BusLink>(std::move(bus), o);
  return fw;
}

// What the bus and the lockstep absorbed during a SIL race: printed after every one.
void print_bus_counters(cfn::bridge::FcLink& link) {
  auto* bus_link = dynamic_cast<cfn::bridge::BusLink*>(&link);
  if (bus_link == nullptr) return;
  const cfn::transport::BusStats b = bus_link->bus().stats();
  const cfn::bridge::LockstepCounters& l = bus_link->lockstep();
  const cfn::proto::RxCounters& rx = bus_link->rx();
  const std::uint64_t rx_errors = rx.not_subscribed + rx.malformed + rx.missing_start + rx.wrong_toggle +
                                  rx.duplicate + rx.crc_error + rx.timed_out + rx.out_of_sessions;
  std::printf("  bus (host end): %llu frames sent, %llu received; %llu step re-sends, %llu late answers; "
              "dropped: %llu foreign, %llu other group, %llu malformed; %llu rx errors (%u crc)\n",
              static_cast<unsigned long long>(b.sent), static_cast<unsigned long long>(b.received),
              static_cast<unsigned long long>(l.retries), static_cast<unsigned long long>(l.stale_answers),
              static_cast<unsigned long long>(b.dropped_foreign),
              static_cast<unsigned long long>(b.dropped_other_group),
              static_cast<unsigned long long>(b.dropped_malformed), static_cast<unsigned long long>(rx_errors),
              rx.crc_error);
  if (const auto s = bus_link->last_status()) {
    std::printf("  firmware heartbeat: %u rx errors, %u decode errors, %u bus drops; steps %u stale, "
                "%u repeated, %u incomplete, %u missed\n",
                s->rx_errors, s->decode_errors, s->bus_dropped, s->stale_steps, s->repeated_steps,
                s->incomplete_steps, s->missed_steps);
  }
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
      o.time_limit_s = a.time_limit_s;
      o.physics = a.physics;
      o.camera_supersample = a.camera_supersample;
      if (!a.inject.empty()) {
        o.faults = cfn::bridge::parse_faults(a.inject);
        o.time_limit_ends_race = true;  // a vehicle that lost its inputs lands: no finish expected
      }
      const fs::path recording =
          fs::path(a.out) / (cfn::world::load_track(file).name + "-" + pilot + ".candump.log");
      Firmware fw = open_firmware(a, recording, networks);
      const auto r = cfn::eval::run_race(o, *fw.link);
      std::printf("%s\n", cfn::eval::result_row(r).c_str());
      print_bus_counters(*fw.link);
      if (auto* bus_link = dynamic_cast<cfn::bridge::BusLink*>(fw.link.get())) bus_link->end_run();
      std::fflush(stdout);
      results.push_back(r);
    }
  }
  if (print_outputs) {
    for (const auto& r : results) {
      std::printf("\n%s with %s: %d crash(es), mean speed %.1f m/s, max %.1f m/s, on track %.0f %% of the time, %.2gx real time\n",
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
  cfn::cli::add_physics_option(*race, args->physics);
  cfn::cli::add_camera_supersample_option(*race, args->camera_supersample);
  race->add_flag("--sil", args->sil, "fly over the CAN bus with fc_sil started as a child process");
  race->add_flag("--sil-connect", args->sil_connect, "fly over the CAN bus with an fc_sil already running")
      ->excludes("--sil");
  race->add_option("--can", args->can, "bus for --sil / --sil-connect")->capture_default_str();
  race->add_option("--fc-sil", args->fc_sil, "fc_sil executable for --sil (default: next to cfn)");
  race->add_option("--inject", args->inject,
                   "faults from simulated time T on: imu-loss@T, estimate-loss@T, camera-loss@T, "
                   "waypoints-loss@T (comma-separated; the race then ends at --time-limit)")
      ->check([](const std::string& text) {
        try {
          cfn::bridge::parse_faults(text);
          return std::string();
        } catch (const std::invalid_argument& e) {
          return std::string(e.what());
        }
      });
  race->add_option("--time-limit", args->time_limit_s, "simulated seconds before the race is stopped")
      ->check(CLI::Range(0.1, 1.0e6))
      ->capture_default_str();
  race->add_option("--answer-timeout-ms", args->answer_timeout_ms,
                   "give up when fc_sil stays silent this long (wall time; lost frames are re-sent long before)")
      ->capture_default_str()->check(CLI::Range(1, 600000));
  race->add_option("--perception-model", args->perception_model,
                   "fly this run-time perception weights file (cfn export --blob-out), not the compiled-in one");
  race->add_option("--cfn-model", args->cfn_model, "fly this run-time CFN weights file");
  cfn::sil::add_waypoint_filter_option(*race, args->waypoint_filter);
  race->callback([args] { fly(*args, true); });

}

const cfn::cli::Registrar registrar{&register_race};

}  // namespace
