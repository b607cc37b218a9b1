// Simulated seconds per wall second of the physics alone, at the race loop's 1 kHz step.
// Counters: `sim_s_per_wall_s` (the figure asked for) and `sim_s_per_cpu_s` (steadier when the
// machine is shared). Usage: bench_physics [--benchmark_repetitions=N]
#include "manoeuvre.hpp"

#include <benchmark/benchmark.h>

#include <chrono>

namespace {

using cfn::physics::IntegrationMethod;
using cfn::physics::Quadrotor;
using cfn::physics::QuadParams;
using cfn::physics::SimOptions;

constexpr double kDt = 1e-3;
constexpr int kStepsPerIteration = 1000;  // one simulated second

using Clock = std::chrono::steady_clock;

void report(benchmark::State& bench, long steps, Clock::time_point start) {
  const double simulated_s = static_cast<double>(steps) * kDt;
  const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  bench.counters["sim_s_per_wall_s"] = simulated_s / wall_s;
  bench.counters["sim_s_per_cpu_s"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
}

// The aggressive manoeuvre, commands recomputed every step (the controller is a few dozen
// flops, negligible next to a physics step).
// `step_s`: the physics step, one internal step each (the commands held as long).
void fly(benchmark::State& bench, IntegrationMethod method, bool through_simbody_integrator = false,
         double step_s = kDt) {
  SimOptions options;
  options.method = method;
  options.step_through_simbody_integrator = through_simbody_integrator;
  options.max_internal_step_s = step_s;
  Quadrotor quad(QuadParams::racing_5inch(), options);
  long steps = 0;
  const Clock::time_point start = Clock::now();
  for (auto _ : bench) {
    cfn::physics::testing::fly_manoeuvre(quad, kStepsPerIteration * kDt, step_s, 1,
                                         [](long, const cfn::physics::RigidState& s) {
                                           benchmark::DoNotOptimize(s.position_m.data());
                                         });
    steps += kStepsPerIteration;
  }
  report(bench, steps, start);
}

void BM_PhysicsDefault(benchmark::State& s) { fly(s, SimOptions{}.method); }
// The same states, stepped by Simbody's RungeKutta2Integrator::stepTo (the reference).
void BM_PhysicsDefaultThroughSimbodyIntegrator(benchmark::State& s) {
  fly(s, SimOptions{}.method, true);
}
void BM_PhysicsRungeKutta3(benchmark::State& s) { fly(s, IntegrationMethod::RungeKutta3); }
void BM_PhysicsRungeKutta3ThroughSimbodyIntegrator(benchmark::State& s) {
  fly(s, IntegrationMethod::RungeKutta3, true);
}
// One RungeKutta3 step per 2 ms command (the firmware's rate): the larger step docs/physics.md
// measured for accuracy and has not adopted.
void BM_PhysicsRungeKutta3TwoMillisecondSteps(benchmark::State& s) {
  fly(s, IntegrationMethod::RungeKutta3, false, 2 * kDt);
}
void BM_PhysicsRungeKuttaMerson(benchmark::State& s) {
  fly(s, IntegrationMethod::RungeKuttaMerson);
}

// Hover: the cheapest case, for comparison.
void BM_PhysicsHover(benchmark::State& bench) {
  Quadrotor quad;
  quad.reset(Eigen::Vector3d(0, 0, 10), 0.0, true);
  const double h = quad.params().hover_command();
  long steps = 0;
  const Clock::time_point start = Clock::now();
  for (auto _ : bench) {
    for (int k = 0; k < kStepsPerIteration; ++k) quad.step({h, h, h, h}, kDt);
    benchmark::DoNotOptimize(quad.state().position_m.data());
    steps += kStepsPerIteration;
  }
  report(bench, steps, start);
}

}  // namespace

BENCHMARK(BM_PhysicsDefault)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhysicsDefaultThroughSimbodyIntegrator)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhysicsRungeKutta3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhysicsRungeKutta3ThroughSimbodyIntegrator)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhysicsRungeKutta3TwoMillisecondSteps)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhysicsRungeKuttaMerson)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhysicsHover)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
