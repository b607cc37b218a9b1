// FlightController: modes, disarmed output, CFN fallback, failsafe trigger / recovery / disarm
// latch, wrap-safe time, stale waypoints.
#include <gtest/gtest.h>

#include <cstdint>

#include "firmware/core/fc/flight_controller.hpp"
#include "firmware/core/math/quat.hpp"

using cfn::fc::Config;
using cfn::fc::FlightController;
using cfn::fc::Input;
using cfn::fc::Mode;
using cfn::fc::Output;
using cfn::fx::Q16;

namespace {
constexpr std::uint32_t kStepUs = 2000;

class FlightControllerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = Config{};
    for (int i = 0; i < 5; ++i) {
      input_.waypoints.body_m[static_cast<std::size_t>(i)] =
          cfn::math::Vec3{Q16::from_int(2 * (i + 1)), Q16::zero(), Q16::zero()};
    }
    input_.arm = true;
    input_.mode = Mode::Manual;
    input_.manual = cfn::fc::Sticks{Q16::from_milli(500), Q16::zero(), Q16::zero(), Q16::zero()};
    input_.estimate.attitude = cfn::math::Quat::identity();
    set_fresh(true);
  }
  void set_fresh(bool fresh) {
    input_.imu_fresh = fresh;
    input_.estimate_fresh = fresh;
    input_.waypoints_fresh = fresh;
  }
  // Runs steps of kStepUs from the current time for `duration_us`; returns the last output.
  Output run(FlightController& fc, std::uint32_t duration_us) {
    Output out{};
    for (std::uint32_t t = 0; t < duration_us; t += kStepUs) {
      out = fc.step(input_);
      input_.time_us += kStepUs;
    }
    return out;
  }
  static bool all_zero(const Output& o) {
    for (const Q16 m : o.motors) {
      if (m != Q16::zero()) return false;
    }
    return true;
  }

  Config config_;
  Input input_;
};
}  // namespace

TEST_F(FlightControllerTest, DisarmedModeCommandsZeroMotors) {
  FlightController fc(config_);
  input_.mode = Mode::Disarmed;
  const Output o = run(fc, 100000);
  EXPECT_TRUE(all_zero(o));
  EXPECT_FALSE(o.telemetry.armed);
  EXPECT_EQ(o.telemetry.mode_active, Mode::Disarmed);
}

TEST_F(FlightControllerTest, ArmSwitchOffCommandsZeroMotorsInAnyMode) {
  FlightController fc(config_);
  input_.arm = false;
  for (const Mode mode : {Mode::Manual, Mode::Pid1, Mode::Pid2, Mode::Cfn}) {
    input_.mode = mode;
    const Output o = run(fc, 10000);
    EXPECT_TRUE(all_zero(o));
    EXPECT_EQ(o.telemetry.mode_requested, mode);
    EXPECT_EQ(o.telemetry.mode_active, Mode::Disarmed);
  }
}

TEST_F(FlightControllerTest, ManualSticksReachTheMotors) {
  FlightController fc(config_);
  input_.manual.aileron = Q16::from_milli(500);
  const Output o = fc.step(input_);
  EXPECT_TRUE(o.telemetry.armed);
  EXPECT_EQ(o.telemetry.mode_active, Mode::Manual);
  EXPECT_EQ(o.telemetry.sticks.aileron, Q16::from_milli(500));
  EXPECT_GT(o.motors[0], o.motors[1]);  // roll right: left motors up
  EXPECT_EQ(o.telemetry.failsafe_flags, 0);
}

TEST_F(FlightControllerTest, PilotModesFlyTheirPilots) {
  FlightController fc1(config_);
  FlightController fc2(config_);
  input_.mode = Mode::Pid1;
  const Output o1 = fc1.step(input_);
  input_.mode = Mode::Pid2;
  const Output o2 = fc2.step(input_);
  EXPECT_EQ(o1.telemetry.mode_active, Mode::Pid1);
  EXPECT_EQ(o2.telemetry.mode_active, Mode::Pid2);
  EXPECT_GT(o2.telemetry.sticks.elevator, o1.telemetry.sticks.elevator);
  EXPECT_GT(o2.motors[3], o2.motors[0]);  // forward tilt: rear motors up
}

TEST_F(FlightControllerTest, CfnWithoutNetworkFallsBackToPid1AndSaysSo) {
  FlightController fc(config_);
  FlightController reference(config_);
  input_.mode = Mode::Cfn;
  Output o = fc.step(input_);
  o = fc.step(input_);
  input_.mode = Mode::Pid1;
  input_.time_us = 0;
  reference.step(input_);
  const Output r = reference.step(input_);
  EXPECT_EQ(o.telemetry.mode_requested, Mode::Cfn);
  EXPECT_EQ(o.telemetry.mode_active, Mode::Pid1);
  EXPECT_NE(o.telemetry.failsafe_flags & cfn::fc::kFlagCfnUnavailable, 0);
  EXPECT_EQ(o.telemetry.cfn_fallback_count, 2u);
  EXPECT_EQ(o.telemetry.sticks.elevator, r.telemetry.sticks.elevator);
}

namespace {
cfn::pilot::PilotStatus hover_network(void*, const cfn::pilot::PilotInput&, cfn::ctl::Sticks& sticks) {
  sticks = cfn::ctl::Sticks{Q16::from_milli(420), Q16::zero(), Q16::from_milli(100), Q16::zero()};
  return cfn::pilot::PilotStatus::Ok;
}
}  // namespace

TEST_F(FlightControllerTest, CfnWithNetworkFliesTheNetwork) {
  config_.pilots.cfn = cfn::pilot::NetworkLink{hover_network, nullptr};
  FlightController fc(config_);
  input_.mode = Mode::Cfn;
  const Output o = fc.step(input_);
  EXPECT_EQ(o.telemetry.mode_active, Mode::Cfn);
  EXPECT_EQ(o.telemetry.failsafe_flags & cfn::fc::kFlagCfnUnavailable, 0);
  EXPECT_EQ(o.telemetry.sticks.elevator, Q16::from_milli(100));
}

TEST_F(FlightControllerTest, FailsafeStartsWhenImuIsOlderThanTheLimit) {
  FlightController fc(config_);
  fc.step(input_);  // fresh at t = 0
  input_.imu_fresh = false;
  // Age exactly 100 ms is still within the limit.
  input_.time_us = config_.stale_limit_us;
  Output o = fc.step(input_);
  EXPECT_EQ(o.telemetry.imu_age_us, config_.stale_limit_us);
  EXPECT_EQ(o.telemetry.failsafe_flags & cfn::fc::kFlagFailsafe, 0);
  // One step later it is stale.
  input_.time_us += kStepUs;
  input_.manual.aileron = Q16::one();  // ignored in failsafe
  o = fc.step(input_);
  EXPECT_NE(o.telemetry.failsafe_flags & cfn::fc::kFlagImuStale, 0);
  EXPECT_EQ(o.telemetry.failsafe_flags & cfn::fc::kFlagEstimateStale, 0);
  EXPECT_NE(o.telemetry.failsafe_flags & cfn::fc::kFlagFailsafe, 0);
  EXPECT_EQ(o.telemetry.sticks.throttle, cfn::fc::failsafe_collective(config_));
  EXPECT_LT(o.telemetry.sticks.throttle, config_.pilots.pid1.hover_throttle);  // descends
  EXPECT_EQ(o.telemetry.sticks.aileron, Q16::zero());
  EXPECT_EQ(o.telemetry.failsafe_count, 1u);
  EXPECT_TRUE(o.telemetry.armed);
}

TEST_F(FlightControllerTest, FailsafeStartsWhenEstimateIsStale) {
  FlightController fc(config_);
  fc.step(input_);
  input_.estimate_fresh = false;
  input_.time_us = config_.stale_limit_us + kStepUs;
  const Output o = fc.step(input_);
  EXPECT_NE(o.telemetry.failsafe_flags & cfn::fc::kFlagEstimateStale, 0);
  EXPECT_NE(o.telemetry.failsafe_flags & cfn::fc::kFlagFailsafe, 0);
}

TEST_F(FlightControllerTest, FreshInputsRecoverFromFailsafe) {
  FlightController fc(config_);
  run(fc, 10000);
  set_fresh(false);
  Output o = run(fc, 500000);
  EXPECT_NE(o.telemetry.failsafe_flags & cfn::fc::kFlagFailsafe, 0);
  set_fresh(true);
  input_.manual.aileron = Q16::from_milli(300);
  o = fc.step(input_);
  EXPECT_EQ(o.telemetry.failsafe_flags, 0);
  EXPECT_EQ(o.telemetry.sticks.aileron, Q16::from_milli(300));
  EXPECT_EQ(o.telemetry.failsafe_count, 1u);
  EXPECT_TRUE(o.telemetry.armed);
}

TEST_F(FlightControllerTest, FailsafeDisarmsAfterItsTimeoutAndLatches) {
  FlightController fc(config_);
  fc.step(input_);
  input_.time_us += kStepUs;
  set_fresh(false);
  // Stale from 102 ms on; failsafe runs for failsafe_disarm_after_us, then the motors stop.
  Output o = run(fc, config_.stale_limit_us + config_.failsafe_disarm_after_us - 4 * kStepUs);
  EXPECT_TRUE(o.telemetry.armed);
  o = run(fc, 10 * kStepUs);
  EXPECT_TRUE(all_zero(o));
  EXPECT_FALSE(o.telemetry.armed);
  EXPECT_NE(o.telemetry.failsafe_flags & cfn::fc::kFlagFailsafeDisarmed, 0);
  EXPECT_EQ(o.telemetry.failsafe_disarm_count, 1u);
  // Fresh data alone does not re-arm: the latch holds until the arm switch is released.
  set_fresh(true);
  o = run(fc, 10 * kStepUs);
  EXPECT_TRUE(all_zero(o));
  input_.arm = false;
  o = fc.step(input_);
  EXPECT_EQ(o.telemetry.failsafe_flags & cfn::fc::kFlagFailsafeDisarmed, 0);
  input_.arm = true;
  o = fc.step(input_);
  EXPECT_TRUE(o.telemetry.armed);
  EXPECT_FALSE(all_zero(o));
}

TEST_F(FlightControllerTest, ArmedWithoutAnySensorDataIsFailsafe) {
  FlightController fc(config_);
  set_fresh(false);
  const Output o = fc.step(input_);
  EXPECT_EQ(o.telemetry.imu_age_us, cfn::fc::kNeverUs);
  EXPECT_NE(o.telemetry.failsafe_flags & cfn::fc::kFlagFailsafe, 0);
}

TEST_F(FlightControllerTest, TimeWrapIsHarmless) {
  FlightController fc(config_);
  input_.time_us = 0xFFFFFFFFU - 5 * kStepUs;
  set_fresh(true);
  run(fc, 4 * kStepUs);
  input_.imu_fresh = false;  // last IMU sample just before the wrap
  const Output o = run(fc, 5 * kStepUs);  // crosses 2^32
  EXPECT_LT(input_.time_us, 20000u);
  EXPECT_EQ(o.telemetry.step_us, kStepUs);
  EXPECT_EQ(o.telemetry.imu_age_us, 5 * kStepUs);
  EXPECT_EQ(o.telemetry.failsafe_flags & cfn::fc::kFlagFailsafe, 0);
}

TEST_F(FlightControllerTest, LongGapCountsAsOneNominalStep) {
  FlightController fc(config_);
  fc.step(input_);
  input_.time_us += 50000;
  const Output o = fc.step(input_);
  EXPECT_EQ(o.telemetry.step_us, config_.nominal_step_us);
}

TEST_F(FlightControllerTest, StaleWaypointsHoverLevelInPilotModes) {
  FlightController fc(config_);
  input_.mode = Mode::Pid2;
  fc.step(input_);
  input_.waypoints_fresh = false;
  input_.time_us += config_.waypoint_stale_limit_us + kStepUs;
  Output o = fc.step(input_);
  EXPECT_NE(o.telemetry.failsafe_flags & cfn::fc::kFlagWaypointsStale, 0);
  EXPECT_EQ(o.telemetry.failsafe_flags & cfn::fc::kFlagFailsafe, 0);
  EXPECT_EQ(o.telemetry.sticks.elevator, Q16::zero());
  EXPECT_EQ(o.telemetry.sticks.throttle, config_.pilots.pid1.hover_throttle);
  // Manual flight does not need waypoints.
  input_.mode = Mode::Manual;
  input_.time_us += kStepUs;
  o = fc.step(input_);
  EXPECT_EQ(o.telemetry.failsafe_flags & cfn::fc::kFlagWaypointsStale, 0);
}

TEST_F(FlightControllerTest, MotorsStayInUnitRange) {
  FlightController fc(config_);
  input_.manual = cfn::fc::Sticks{Q16::one(), Q16::one(), -Q16::one(), Q16::one()};
  input_.imu.gyro_rad_s = cfn::math::Vec3{-Q16::from_int(10), Q16::from_int(10), -Q16::from_int(10)};
  const Output o = run(fc, 20000);
  for (const Q16 m : o.motors) {
    EXPECT_GE(m, Q16::zero());
    EXPECT_LE(m, Q16::one());
  }
}
