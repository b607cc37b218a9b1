// ns per FlightController::step in PID2 mode: pilot (atan2, rotations), angle and rate loops,
// mixer. Inputs vary a little every step so nothing is constant-folded; simulated time only.
#include <benchmark/benchmark.h>

#include <cstdint>

#include "firmware/core/fc/flight_controller.hpp"
#include "firmware/core/math/quat.hpp"

namespace {

using cfn::fx::Q16;

void BM_FlightControllerStepPid2(benchmark::State& state) {
  cfn::fc::FlightController fc(cfn::fc::Config{});
  cfn::fc::Input in{};
  in.arm = true;
  in.mode = cfn::fc::Mode::Pid2;
  in.imu_fresh = true;
  in.estimate_fresh = true;
  in.waypoints_fresh = true;
  in.estimate.attitude = cfn::math::from_euler(
      cfn::math::Euler{Q16::from_milli(100), Q16::from_milli(-50), Q16::from_milli(300)});
  in.estimate.velocity_body_m_s = cfn::math::Vec3{Q16::from_int(8), Q16::from_milli(300), Q16::from_milli(-100)};
  for (int i = 0; i < 5; ++i) {
    in.waypoints.body_m[static_cast<std::size_t>(i)] =
        cfn::math::Vec3{Q16::from_int(3 * (i + 1)), Q16::from_milli(400 * i), Q16::from_milli(-100 * i)};
  }
  std::int32_t k = 0;
  for (auto _ : state) {
    k = (k + 1) & 1023;
    in.imu.gyro_rad_s = cfn::math::Vec3{Q16::from_raw(k * 64), Q16::from_raw(-k * 32), Q16::from_raw(k * 16)};
    in.waypoints.body_m[3].y = Q16::from_raw(k * 256 - 131072);
    const cfn::fc::Output out = fc.step(in);
    benchmark::DoNotOptimize(out);
    in.time_us += 2000;
  }
}
BENCHMARK(BM_FlightControllerStepPid2);

}  // namespace

BENCHMARK_MAIN();
