// Real-time factors of the simulator (simulated seconds per wall second, the "sim_s" rate
// counter): physics alone, physics with the camera at 60 Hz, a whole in-process race with and
// without the camera, and the paper's system (camera + int8 perception + CFN in the firmware);
// and the trajectory plot of a 20 s race, to compare with the race itself; then physics alone,
// the ground-truth race and the paper's system with the step before 2026-12-25 (`--physics
// rk2-1ms`), and the camera races at two times supersampling (`--camera-supersample 2`). Every
// race takes RaceOptions' defaults unless named: the physics step kDefaultPhysics and the
// camera at render::kShippedSupersample.
// A benchmark, not a test: compare the rows of one run (tools/bench/bench_table.py does).
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/episode.hpp"
#include "host_sim/eval/race.hpp"
#include "host_sim/eval/scene.hpp"
#include "host_sim/eval/trajectory_plot.hpp"
#include "host_sim/physics/quadrotor.hpp"
#include "host_sim/render/camera.hpp"
#include "host_sim/world/referee.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <vector>

namespace {

namespace fs = std::filesystem;
const fs::path kTrack = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/test/test-01-oval.json";
constexpr double kSimSeconds = 10.0;

// physics: the race's physics step (cfn::eval::PhysicsStep), as Episode sets it up.
void fly_hover(benchmark::State& state, bool camera_on, cfn::eval::PhysicsStep physics = cfn::eval::kDefaultPhysics) {
  const auto track = cfn::world::load_track(kTrack);
  const cfn::world::Centerline centerline(track.points());
  const cfn::world::Referee referee(track, centerline);
  cfn::render::Camera camera(cfn::eval::scene_of(track, centerline, referee.gates()));
  const uint64_t step_us = cfn::eval::physics_step_us_of(physics);
  cfn::physics::Quadrotor quad(cfn::physics::QuadParams::racing_5inch(), cfn::eval::sim_options_of(physics));
  const double hover = quad.params().hover_command();
  for (auto _ : state) {
    quad.reset(track.path.front().pos, 0.0);
    uint64_t next_frame_us = 0, k = 0;
    for (uint64_t t_us = 0; t_us < static_cast<uint64_t>(kSimSeconds * 1e6); t_us += step_us) {
      if (camera_on && t_us >= next_frame_us) {
        benchmark::DoNotOptimize(camera.render_gray(quad.state().position_m, quad.state().attitude, t_us * 1e-6).data);
        next_frame_us = ++k * 1000000ull / 60;
      }
      quad.step({hover, hover, hover, hover}, static_cast<double>(step_us) * 1e-6);
    }
  }
  state.counters["sim_s"] = benchmark::Counter(kSimSeconds * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_PhysicsAlone(benchmark::State& state) { fly_hover(state, false); }
void BM_PhysicsWithCamera60Hz(benchmark::State& state) { fly_hover(state, true); }
// `--physics rk2-1ms`, the default until 2026-12-25 (docs/physics.md).
void BM_PhysicsAloneRk2Every1ms(benchmark::State& state) {
  fly_hover(state, false, cfn::eval::PhysicsStep::Rk2Every1ms);
}

constexpr double kRaceSeconds = 20.0;

// pid2 on ground truth (with or without the camera rendered), or the paper's system: the CFN
// flying on the perception network's waypoints.
enum class Flown { GroundTruth, GroundTruthWithCamera, PaperSystem };

void race(benchmark::State& state, Flown flown,
          cfn::eval::PhysicsStep physics = cfn::eval::kDefaultPhysics,
          int camera_supersample = cfn::render::kShippedSupersample) {
  double sim_s = 0.0;
  for (auto _ : state) {
    cfn::eval::RaceOptions o;
    o.track_file = kTrack;
    o.physics = physics;
    o.camera_supersample = camera_supersample;
    o.pilot = flown == Flown::PaperSystem ? "cfn" : "pid2";
    o.camera = flown != Flown::GroundTruth;
    o.perception = flown == Flown::PaperSystem;
    o.time_limit_s = kRaceSeconds;  // ends the race before its plot is drawn
    o.time_limit_ends_race = true;
    o.show_progress = false;
    o.out_dir = fs::temp_directory_path() / "cfn-bench-race";
    cfn::bridge::InProcessLink link;
    sim_s += cfn::eval::run_race(o, link).time_s;
  }
  state.counters["sim_s"] = benchmark::Counter(sim_s, benchmark::Counter::kIsRate);
}

void BM_RaceInProcess(benchmark::State& state) { race(state, Flown::GroundTruth); }
void BM_RaceInProcessWithCamera(benchmark::State& state) { race(state, Flown::GroundTruthWithCamera); }
void BM_RacePaperSystemInProcess(benchmark::State& state) { race(state, Flown::PaperSystem); }
// The physics step before 2026-12-25, RungeKutta2 every 1 ms: it answers no goal
// (docs/performance.md).
void BM_RaceInProcessRk2Every1ms(benchmark::State& state) {
  race(state, Flown::GroundTruth, cfn::eval::PhysicsStep::Rk2Every1ms);
}
void BM_RacePaperSystemInProcessRk2Every1ms(benchmark::State& state) {
  race(state, Flown::PaperSystem, cfn::eval::PhysicsStep::Rk2Every1ms);
}
// The camera at two times supersampling (`--camera-supersample 2`): not the shipped network's
// camera, so these answer no goal (docs/performance.md).
void BM_RaceInProcessWithCameraSupersample2(benchmark::State& state) {
  race(state, Flown::GroundTruthWithCamera, cfn::eval::kDefaultPhysics, 2);
}
void BM_RacePaperSystemInProcessSupersample2(benchmark::State& state) {
  race(state, Flown::PaperSystem, cfn::eval::kDefaultPhysics, 2);
}

// The plot of a 20 s race: one sample per 500 Hz firmware step, as the flight log has them,
// along the track's centerline at a varying speed.
void BM_TrajectoryPlot20s(benchmark::State& state) {
  const auto track = cfn::world::load_track(kTrack);
  const cfn::world::Centerline centerline(track.points());
  const cfn::world::Referee referee(track, centerline);
  const auto plot_track = cfn::eval::plot_track_of(track, centerline, referee.gates());
  std::vector<cfn::eval::PlotSample> samples;
  const int n = static_cast<int>(kRaceSeconds * 500);
  for (int i = 0; i < n; ++i) {
    const double t = i / 500.0, speed = 8.0 + 4.0 * std::sin(0.5 * t);
    samples.push_back({centerline.position(speed * t), speed, true});
  }
  const auto path = fs::temp_directory_path() / "cfn-bench-plot.png";
  for (auto _ : state) cfn::eval::write_trajectory_png(path, plot_track, samples, {}, "bench", 25.0);
  state.counters["sim_s"] = benchmark::Counter(kRaceSeconds * state.iterations(), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_PhysicsAlone)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhysicsWithCamera60Hz)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RaceInProcess)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RaceInProcessWithCamera)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RacePaperSystemInProcess)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TrajectoryPlot20s)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhysicsAloneRk2Every1ms)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RaceInProcessRk2Every1ms)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RacePaperSystemInProcessRk2Every1ms)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RaceInProcessWithCameraSupersample2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RacePaperSystemInProcessSupersample2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
