// fc_sil: the flight controller firmware as its own process on a CAN bus (software in the
// loop). It steps only on the host's ClockTick frames; see docs/sil.md.
#include "firmware/platform/posix/sil_loop.hpp"
#include "firmware/platform/posix/waypoint_filter_option.hpp"
#include "firmware/platform/posix/weights_file.hpp"
#include "transport/bus.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <fstream>
#include <stdexcept>
#include <string>

namespace {
// Set by SIGTERM / SIGINT (`cfn race --sil` stops its child with SIGTERM): the loop ends cleanly.
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop = true; }

// Run-time weights (--perception-model / --cfn-model), read once at start.
cfn::nn::PerceptionStorage g_perception;
cfn::nn::CfnStorage g_cfn;
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fc_sil: flight controller firmware on a CAN bus, in lockstep with the host"};
  std::string spec = "udp://239.74.163.2:43113";
  int node_id = 10;
  int idle_ms = 0;
  int host_timeout_ms = 60000;
  std::string record;  // generous: a paused host (debugger, SIGSTOP) is not gone
  app.add_option("--can", spec, "bus: udp://GROUP:PORT, socketcan:IFACE")->capture_default_str();
  app.add_option("--node-id", node_id, "Cyphal node-ID of the flight controller")
      ->capture_default_str()->check(CLI::Range(1, 127));
  app.add_option("--exit-after-idle-ms", idle_ms, "exit when no frame arrives for this long (0: never)")
      ->capture_default_str()->check(CLI::Range(0, 86'400'000));
  app.add_option("--host-timeout-ms", host_timeout_ms,
                 "after the first ClockTick, exit when none arrives for this long (0: never)")
      ->capture_default_str()->check(CLI::Range(0, 86'400'000));
  app.add_option("--record", record,
                 "candump recording of the bus at the firmware end (what it received and sent)");
  std::string perception_model, cfn_model;
  app.add_option("--perception-model", perception_model,
                 "run-time perception weights file (cfn export --blob-out); default: the compiled-in weights");
  app.add_option("--cfn-model", cfn_model, "run-time CFN weights file; default: the compiled-in weights");
  double waypoint_filter = cfn::sil::default_waypoint_filter_gain();
  cfn::sil::add_waypoint_filter_option(app, waypoint_filter);
  CLI11_PARSE(app, argc, argv);
  try {
    cfn::node::Networks networks;
    // The host chooses the waypoint source per run, so the filter applies whenever it is perception.
    networks.perception_filter = cfn::sil::waypoint_filter_of(waypoint_filter, true);
    if (!perception_model.empty()) networks.perception = &cfn::sil::load_weights_file(perception_model, g_perception);
    if (!cfn_model.empty()) networks.cfn = &cfn::sil::load_weights_file(cfn_model, g_cfn);
    auto bus = cfn::transport::open_bus(spec);
    cfn::sil::SilOptions o;
    o.node_id = static_cast<std::uint8_t>(node_id);
    o.networks = networks;
    o.exit_after_idle = std::chrono::milliseconds(idle_ms);
    o.host_timeout = std::chrono::milliseconds(host_timeout_ms);
    std::ofstream recording;
    if (!record.empty()) {
      recording.open(record, std::ios::trunc);
      if (!recording) throw std::runtime_error(record + ": cannot open the recording for writing");
      o.record = &recording;
    }
    std::fprintf(stderr, "fc_sil: node %d on %s\n", node_id, bus->spec().c_str());
    std::signal(SIGTERM, on_stop_signal);
    std::signal(SIGINT, on_stop_signal);
    const cfn::sil::SilResult r = cfn::sil::run_sil(*bus, o, &g_stop);
    std::fprintf(stderr, "fc_sil: exiting (%s): %llu steps, %llu frames in, %llu out\n",
                 r.reason.c_str(), static_cast<unsigned long long>(r.steps),
                 static_cast<unsigned long long>(r.frames_in),
                 static_cast<unsigned long long>(r.frames_out));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fc_sil: %s\n", e.what());
    return 1;
  }
}
