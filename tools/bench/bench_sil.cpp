// bench_sil: real-time factor (simulated seconds per wall second) of one race flown over the udp
// bus against a separate fc_sil process, and of the same race in-process, plus the bus frame
// rate, measured in one run. The udp bus only on loopback in a private network namespace:
//   tests/transport/netns_run.sh build/<dir>/tools/bench_sil [--track FILE] [--time-limit S]
//       [--pilot pid1|pid2|cfn] [--perception]
// (--pilot cfn --perception is the paper's system: the CFN on the perception network's waypoints.)
#include "host_sim/bridge/bus_link.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/race.hpp"

#include <CLI/CLI.hpp>

#include "transport/udp_multicast.hpp"

#include <chrono>
#include <cstdio>
#include <optional>
#include <filesystem>
#include <string>

namespace {


struct Run {
  double sim_s = 0, wall_s = 0;
};

// Flies the race; a race cut by the time limit still counts its simulated time.
Run fly(const cfn::eval::RaceOptions& o, cfn::bridge::FcLink& link) {
  const auto start = std::chrono::steady_clock::now();
  Run r;
  try {
    r.sim_s = cfn::eval::run_race(o, link).time_s;
  } catch (const cfn::bridge::FcTimeout&) {
    throw;
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find("time limit") == std::string::npos) throw;
    r.sim_s = o.time_limit_s;
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_sil: real-time factor over the udp bus (fc_sil process) vs in-process"};
  std::string track = "host_sim/tracks/test/test-01-oval.json";
  std::string spec = "udp://239.74.163.2:43113";
  std::string out = "out/bench-sil";
  double time_limit_s = 600;
  std::string pilot = "pid1";
  bool perception = false;
  bool faults = true;
  app.add_option("--track", track, "track file")->capture_default_str();
  app.add_option("--can", spec, "bus")->capture_default_str();
  app.add_option("--out", out, "folder for the flight logs")->capture_default_str();
  app.add_option("--time-limit", time_limit_s, "simulated seconds at most")->capture_default_str();
  app.add_option("--pilot", pilot, "pid1 | pid2 | cfn")->capture_default_str();
  app.add_flag("--perception", perception, "waypoints from the firmware's perception CNN (the camera runs)");
  app.add_flag("--faults,!--no-faults", faults, "also fly the race with 1 % bus faults (slow: re-sends wait)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    if (spec.rfind("udp", 0) == 0 && !cfn::transport::only_loopback_interfaces())
      throw std::runtime_error("refusing the udp bus outside a private network namespace; run via "
                               "tests/transport/netns_run.sh");
    std::filesystem::create_directories(out);
    cfn::eval::RaceOptions o;
    o.track_file = track;
    o.out_dir = out;
    o.time_limit_s = time_limit_s;
    o.show_progress = false;
    o.pilot = pilot;
    o.perception = perception;

    o.run_name = "in-process";
    cfn::bridge::InProcessLink in_process;
    const Run a = fly(o, in_process);

    o.run_name = "sil";
    auto bus = cfn::transport::open_bus(spec);
    cfn::bridge::FcSilProcess fc_sil(cfn::bridge::find_fc_sil_next_to_self(), spec);
    cfn::bridge::BusLink link(std::move(bus));
    const Run b = fly(o, link);
    const double frames = double(link.frames_sent() + link.frames_received());

    // The cost of the fault tolerance: the same race with 1 % of the frames each side sends
    // dropped, duplicated, reordered and delayed (each), re-sent by the lockstep until whole.
    std::optional<Run> c;
    std::uint64_t retries = 0;
    if (faults) {
      o.run_name = "sil-faults";
      const std::string fault_rates = "drop=0.01&duplicate=0.01&reorder=0.01&delay=0.01";
      // The faults replace the spec's query; its wire format, if it names one, stays.
      const std::size_t query = spec.find('?');
      std::string base = spec.substr(0, query) + "?";
      if (const std::size_t f = spec.find("format=", query); query != std::string::npos && f != std::string::npos)
        base += spec.substr(f, spec.find('&', f) - f) + "&";
      auto faulty_bus = cfn::transport::open_bus(base + "seed=21&" + fault_rates);
      cfn::bridge::FcSilProcess faulty_fc_sil(cfn::bridge::find_fc_sil_next_to_self(), base + "seed=22&" + fault_rates);
      cfn::bridge::BusLinkOptions fo;
      fo.peer_exited = [&faulty_fc_sil] { return faulty_fc_sil.exited(); };
      cfn::bridge::BusLink faulty_link(std::move(faulty_bus), fo);
      c = fly(o, faulty_link);
      retries = faulty_link.lockstep().retries;
    }

    std::printf("track %s, pilot %s on %s waypoints, %.2f s simulated\n", track.c_str(), pilot.c_str(),
                perception ? "perception" : "ground-truth", a.sim_s);
    std::printf("in-process      %8.2f s wall  %7.1fx real time\n", a.wall_s, a.sim_s / a.wall_s);
    std::printf("udp + fc_sil    %8.2f s wall  %7.1fx real time  (%.3f of in-process)\n", b.wall_s,
                b.sim_s / b.wall_s, a.wall_s / b.wall_s);
    std::printf("bus             %8.0f frames  %9.0f frames/s wall  (%.0f sent, %.0f received)\n",
                frames, frames / b.wall_s, double(link.frames_sent()), double(link.frames_received()));
    if (c) {
      std::printf("udp, 1%% faults  %8.2f s wall  %7.1fx real time  (%.2f of fault-free udp; %llu step re-sends)\n",
                  c->wall_s, c->sim_s / c->wall_s, b.wall_s / c->wall_s, static_cast<unsigned long long>(retries));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_sil: %s\n", e.what());
    return 1;
  }
}
