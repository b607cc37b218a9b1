// Measures the integration error of the physics step: the manoeuvre of manoeuvre.hpp flown for
// 5 s with commands at 1 kHz, once per integration method and step size, against a reference
// flown with 0.05 ms steps (RungeKuttaMerson). Prints the largest position error in mm and
// the cost in CPU time. A second table holds the commands for 2 ms (the firmware's 500 Hz), the
// candidates for a larger physics step. Usage: physics_convergence
#include "manoeuvre.hpp"

#include <ctime>
#include <cstdio>
#include <vector>

using namespace cfn::physics;

namespace {

constexpr double kDurationS = 5.0;
constexpr double kControlPeriodS = 1e-3;

struct Run {
  std::vector<Eigen::Vector3d> positions;
  double max_speed_m_s = 0;
  double max_rate_rad_s = 0;
  double cpu_s = 0;  // process CPU time: the machine is shared, wall time is noisy
};

Run fly(IntegrationMethod method, int substeps, double control_period_s = kControlPeriodS) {
  SimOptions options;
  options.method = method;
  options.max_internal_step_s = control_period_s / substeps;
  Quadrotor quad(QuadParams::racing_5inch(), options);
  Run run;
  const std::clock_t start = std::clock();
  testing::fly_manoeuvre(quad, kDurationS, control_period_s, substeps,
                         [&](long, const RigidState& s) {
                           run.positions.push_back(s.position_m);
                           run.max_speed_m_s = std::max(run.max_speed_m_s,
                                                        s.velocity_world_m_s.norm());
                           run.max_rate_rad_s = std::max(run.max_rate_rad_s,
                                                         s.angular_velocity_body_rad_s.norm());
                         });
  run.cpu_s = double(std::clock() - start) / CLOCKS_PER_SEC;
  return run;
}

double max_error_mm(const Run& a, const Run& b) {
  double e = 0;
  for (size_t i = 0; i < a.positions.size(); ++i) {
    e = std::max(e, (a.positions[i] - b.positions[i]).norm());
  }
  return e * 1e3;
}

}  // namespace

int main() {
  const Run reference = fly(IntegrationMethod::RungeKuttaMerson, 20);
  std::printf("manoeuvre: %.1f s, max speed %.1f m/s, max body rate %.1f rad/s\n", kDurationS,
              reference.max_speed_m_s, reference.max_rate_rad_s);
  std::printf("reference: RungeKuttaMerson 0.05 ms\n");
  std::printf("%-20s %8s %16s %14s\n", "method", "step_ms", "max_pos_err_mm", "sim_s_per_cpu_s");
  const struct {
    IntegrationMethod method;
    const char* name;
  } methods[] = {{IntegrationMethod::RungeKuttaMerson, "RungeKuttaMerson"},
                 {IntegrationMethod::RungeKutta3, "RungeKutta3"},
                 {IntegrationMethod::RungeKutta2, "RungeKutta2"},
                 {IntegrationMethod::SemiExplicitEuler2, "SemiExplicitEuler2"},
                 {IntegrationMethod::SemiExplicitEuler, "SemiExplicitEuler"}};
  for (const auto& m : methods) {
    for (int substeps : {1, 2, 10}) {
      const Run run = fly(m.method, substeps);
      std::printf("%-20s %8.3f %16.6f %14.1f\n", m.name, kControlPeriodS / substeps * 1e3,
                  max_error_mm(run, reference), kDurationS / run.cpu_s);
    }
  }

  // Commands held 2 ms, as the firmware's 500 Hz step holds them in a race: one step per
  // command (2 ms) against two (1 ms, what races fly today), against the same schedule flown
  // with RungeKuttaMerson at 0.05 ms.
  constexpr double kFirmwarePeriodS = 2e-3;
  const Run reference_2ms = fly(IntegrationMethod::RungeKuttaMerson, 40, kFirmwarePeriodS);
  std::printf("\ncommands held 2 ms; reference: RungeKuttaMerson 0.05 ms\n");
  std::printf("%-20s %8s %16s %14s\n", "method", "step_ms", "max_pos_err_mm", "sim_s_per_cpu_s");
  for (const auto& m : methods) {
    if (m.method == IntegrationMethod::RungeKuttaMerson) continue;
    for (int substeps : {1, 2}) {
      const Run run = fly(m.method, substeps, kFirmwarePeriodS);
      std::printf("%-20s %8.3f %16.6f %14.1f\n", m.name, kFirmwarePeriodS / substeps * 1e3,
                  max_error_mm(run, reference_2ms), kDurationS / run.cpu_s);
    }
  }
  return 0;
}
