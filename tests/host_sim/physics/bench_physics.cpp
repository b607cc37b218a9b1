// Simulated seconds per wall second of the physics alone, at the race loop's 1 kHz step.
// The counter `sim_s_per_s` is that figure (reported against CPU time, since the build machine
// is shared; wall time is in the "Time" column). Usage: bench_physics [--benchmark_repetitions=N]
#include "manoeuvre.hpp"

#include <benchmark/benchmark.h>

namespace {

using cfn::physics::IntegrationMethod;
using cfn::physics::Quadrotor;
using cfn::physics::QuadParams;
using cfn::physics::SimOptions;

constexpr double kDt = 1e-3;
constexpr int kStepsPerIteration = 1000;  // one simulated second

// The aggressive manoeuvre, commands recomputed every step (the controller is a few dozen
// flops, negligible next to a physics step).
void fly(benchmark::State& bench, IntegrationMethod method) {
  SimOptions options;
  options.method = method;
  Quadrotor quad(QuadParams::racing_5inch(), options);
  long steps = 0;
  for (auto _ : bench) {
    cfn::physics::testing::fly_manoeuvre(quad, kStepsPerIteration * kDt, kDt, 1,
                                         [](long, const cfn::physics::RigidState& s) {
                                           benchmark::DoNotOptimize(s.position_m.data());
                                         });
    steps += kStepsPerIteration;
  }
  bench.counters["sim_s_per_s"] =
      benchmark::Counter(static_cast<double>(steps) * kDt, benchmark::Counter::kIsRate);
}

void BM_PhysicsDefault(benchmark::State& s) { fly(s, SimOptions{}.method); }
void BM_PhysicsRungeKutta3(benchmark::State& s) { fly(s, IntegrationMethod::RungeKutta3); }
void BM_PhysicsRungeKuttaMerson(benchmark::State& s) {
  fly(s, IntegrationMethod::RungeKuttaMerson);
}

// Hover: the cheapest case, for comparison.
void BM_PhysicsHover(benchmark::State& bench) {
  Quadrotor quad;
  quad.reset(Eigen::Vector3d(0, 0, 10), 0.0, true);
  const double h = quad.params().hover_command();
  long steps = 0;
  for (auto _ : bench) {
    for (int k = 0; k < kStepsPerIteration; ++k) quad.step({h, h, h, h}, kDt);
    benchmark::DoNotOptimize(quad.state().position_m.data());
    steps += kStepsPerIteration;
  }
  bench.counters["sim_s_per_s"] =
      benchmark::Counter(static_cast<double>(steps) * kDt, benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_PhysicsDefault)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhysicsRungeKutta3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhysicsRungeKuttaMerson)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhysicsHover)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
