// Real-time factors of the simulator (simulated seconds per wall second, the "sim_s" rate
// counter): physics alone, physics with the camera at 60 Hz, and a whole in-process race
// with and without the camera. A benchmark, not a test: compare the rows of one run.
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/race.hpp"
#include "host_sim/eval/scene.hpp"
#include "host_sim/physics/quadrotor.hpp"
#include "host_sim/render/camera.hpp"
#include "host_sim/world/referee.hpp"

#include <benchmark/benchmark.h>

#include <filesystem>

namespace {

namespace fs = std::filesystem;
const fs::path kTrack = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/test/test-01-oval.json";
constexpr double kSimSeconds = 10.0;

void fly_hover(benchmark::State& state, bool camera_on) {
  const auto track = cfn::world::load_track(kTrack);
  const cfn::world::Centerline centerline(track.points());
  const cfn::world::Referee referee(track, centerline);
  cfn::render::Camera camera(cfn::eval::scene_of(track, centerline, referee.gates()));
  cfn::physics::Quadrotor quad;
  const double hover = quad.params().hover_command();
  for (auto _ : state) {
    quad.reset(track.path.front().pos, 0.0);
    uint64_t next_frame_us = 0, k = 0;
    for (uint64_t t_us = 0; t_us < static_cast<uint64_t>(kSimSeconds * 1e6); t_us += 1000) {
      if (camera_on && t_us >= next_frame_us) {
        benchmark::DoNotOptimize(camera.render_gray(quad.state().position_m, quad.state().attitude, t_us * 1e-6).data);
        next_frame_us = ++k * 1000000ull / 60;
      }
      quad.step({hover, hover, hover, hover}, 1e-3);
    }
  }
  state.counters["sim_s"] = benchmark::Counter(kSimSeconds * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_PhysicsAlone(benchmark::State& state) { fly_hover(state, false); }
void BM_PhysicsWithCamera60Hz(benchmark::State& state) { fly_hover(state, true); }

void race(benchmark::State& state, bool camera_on) {
  double sim_s = 0.0;
  for (auto _ : state) {
    cfn::eval::RaceOptions o;
    o.track_file = kTrack;
    o.pilot = "pid2";
    o.camera = camera_on;
    o.time_limit_s = 20.0;
    o.time_limit_ends_race = true;
    o.show_progress = false;
    o.out_dir = fs::temp_directory_path() / "cfn-bench-race";
    cfn::bridge::InProcessLink link;
    sim_s += cfn::eval::run_race(o, link).time_s;
  }
  state.counters["sim_s"] = benchmark::Counter(sim_s, benchmark::Counter::kIsRate);
}

void BM_RaceInProcess(benchmark::State& state) { race(state, false); }
void BM_RaceInProcessWithCamera(benchmark::State& state) { race(state, true); }

}  // namespace

BENCHMARK(BM_PhysicsAlone)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhysicsWithCamera60Hz)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RaceInProcess)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RaceInProcessWithCamera)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
