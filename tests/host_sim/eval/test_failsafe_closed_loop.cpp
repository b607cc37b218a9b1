// The core's failsafe in closed loop with the simulated quad: the IMU, the state estimate or both
// stop arriving at 10 m, level or at 30 degrees of bank, at speed. From the loss on the vehicle
// must never climb, descend no faster than a bound, level (with one source left), never rotate
// past a bound, and stop its motors no later than the configured failsafe time.
#include "firmware/core/fc/flight_controller.hpp"
#include "host_sim/bridge/sim_messages.hpp"
#include "host_sim/physics/quadrotor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace {

using cfn::fx::Q16;

constexpr double kPi = 3.14159265358979323846;
constexpr uint64_t kPhysicsStepUs = 1000;
constexpr uint64_t kFirmwareStepUs = 2000;
constexpr uint64_t kLossAtUs = 500000;  // 0.5 s of normal flight first

// Bounds the tests assert (docs/firmware-core.md states them).
constexpr double kMaxClimbM = 0.25;          // above the height at the loss
constexpr double kMaxDescentRateMS = 4.0;    // downward speed while airborne
constexpr double kMaxRotationRad = 50.0 * kPi / 180.0;  // from the attitude at the loss
constexpr double kLevelTiltRad = 10.0 * kPi / 180.0;    // tilt 1.5 s after the loss
constexpr uint64_t kLevelAfterUs = 1500000;

Q16 q16(double v) { return Q16::from_raw(cfn::bridge::to_q16(v)); }
cfn::math::Vec3 q16(const Eigen::Vector3d& v) { return {q16(v.x()), q16(v.y()), q16(v.z())}; }

enum Lost : unsigned { kImu = 1U, kEstimate = 2U };

struct Flight {
  double z_at_loss = 0.0;
  double max_climb_m = -1e9;          // max (z - z_at_loss) after the loss
  double max_descent_rate = 0.0;      // max -vz while airborne, after the loss
  double max_rotation_rad = 0.0;      // max angle between attitude and attitude at the loss
  double max_tilt_after_level_rad = 0.0;
  double touchdown_s = -1.0;          // first ground contact after the loss
  double motors_off_s = -1.0;         // first step with all motors 0 after the loss
  bool failsafe_seen = false;
  bool disarm_latched = false;
  bool motors_equal_without_feedback = true;
};

double tilt_rad(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d up = q * Eigen::Vector3d::UnitZ();
  return std::acos(std::clamp(up.z(), -1.0, 1.0));
}

Flight fly(unsigned lost, double bank_rad, double speed_m_s, double seconds) {
  cfn::physics::Quadrotor quad;
  cfn::physics::RigidState start;
  start.position_m = {0.0, 0.0, 10.0};
  start.attitude = Eigen::Quaterniond(Eigen::AngleAxisd(bank_rad, Eigen::Vector3d::UnitX()));
  start.velocity_world_m_s = {speed_m_s, 0.0, 0.0};
  quad.reset(start);

  cfn::fc::Config config;
  cfn::fc::FlightController fc(config);
  cfn::fc::Input in;
  in.arm = true;
  in.mode = cfn::fc::Mode::Manual;
  // Hold the bank (angle mode) and the height (collective / cos bank) until the loss.
  const double hover = quad.params().hover_command();
  in.manual = {q16(std::min(1.0, hover / std::cos(bank_rad))), q16(bank_rad / 0.96), Q16::zero(), Q16::zero()};

  Flight f;
  Eigen::Quaterniond at_loss = Eigen::Quaterniond::Identity();
  std::array<double, 4> motors{};
  const uint64_t end_us = static_cast<uint64_t>(seconds * 1e6);
  for (uint64_t t = 0; t < end_us; t += kPhysicsStepUs) {
    const auto& s = quad.state();
    const bool after_loss = t >= kLossAtUs;
    if (t == kLossAtUs) {
      f.z_at_loss = s.position_m.z();
      at_loss = s.attitude;
    }
    if (t % kFirmwareStepUs == 0) {
      const cfn::physics::ImuReading imu = quad.imu();
      in.time_us = static_cast<uint32_t>(t);
      in.imu_fresh = !(after_loss && (lost & kImu));
      in.imu = {q16(imu.gyro_rad_s), q16(imu.accel_m_s2)};
      in.estimate_fresh = !(after_loss && (lost & kEstimate));
      const Eigen::Quaterniond q = s.attitude.normalized();
      in.estimate.attitude = {q16(q.w()), q16(q.x()), q16(q.y()), q16(q.z())};
      in.estimate.velocity_body_m_s = q16(Eigen::Vector3d(q.conjugate() * s.velocity_world_m_s));
      const cfn::fc::Output out = fc.step(in);
      for (size_t i = 0; i < 4; ++i) motors[i] = out.motors[i].raw() / 65536.0;
      const uint16_t flags = out.telemetry.failsafe_flags;
      if (flags & cfn::fc::kFlagFailsafe) f.failsafe_seen = true;
      if (flags & cfn::fc::kFlagFailsafeDisarmed) f.disarm_latched = true;
      if ((flags & cfn::fc::kFlagFailsafe) && lost == (kImu | kEstimate)) {
        f.motors_equal_without_feedback &= motors[0] == motors[1] && motors[1] == motors[2] && motors[2] == motors[3];
      }
      const bool all_off = std::all_of(motors.begin(), motors.end(), [](double m) { return m == 0.0; });
      if (after_loss && all_off && f.motors_off_s < 0) f.motors_off_s = t * 1e-6;
    }
    if (after_loss) {
      const bool airborne = !quad.on_ground();
      f.max_climb_m = std::max(f.max_climb_m, s.position_m.z() - f.z_at_loss);
      if (airborne) f.max_descent_rate = std::max(f.max_descent_rate, -s.velocity_world_m_s.z());
      if (!airborne && f.touchdown_s < 0) f.touchdown_s = t * 1e-6;
      f.max_rotation_rad = std::max(f.max_rotation_rad, at_loss.angularDistance(s.attitude));
      if (airborne && t >= kLossAtUs + kLevelAfterUs) {
        f.max_tilt_after_level_rad = std::max(f.max_tilt_after_level_rad, tilt_rad(s.attitude));
      }
    }
    quad.step(motors, kPhysicsStepUs * 1e-6);
  }
  return f;
}

void expect_safe_descent(const Flight& f, bool levels) {
  const cfn::fc::Config config;
  EXPECT_TRUE(f.failsafe_seen);
  EXPECT_LE(f.max_climb_m, kMaxClimbM) << "climbed";
  EXPECT_LE(f.max_descent_rate, kMaxDescentRateMS) << "descent too fast";
  EXPECT_LE(f.max_rotation_rad, kMaxRotationRad) << "rotated too far (rad)";
  if (levels) {
    EXPECT_LE(f.max_tilt_after_level_rad, kLevelTiltRad) << "did not level (rad)";
  }
  EXPECT_GT(f.touchdown_s, 0.0) << "never reached the ground";
  // Disarmed (motors 0, latched) no later than stale limit + failsafe time after the loss.
  const double disarm_by_s = (kLossAtUs + config.stale_limit_us + config.failsafe_disarm_after_us) * 1e-6 + 0.01;
  EXPECT_GT(f.motors_off_s, 0.0) << "motors never stopped";
  EXPECT_LE(f.motors_off_s, disarm_by_s);
  EXPECT_TRUE(f.disarm_latched);
}

constexpr double kFlightS = 13.0;
constexpr double kBank = 30.0 * kPi / 180.0;

TEST(FailsafeClosedLoop, ImuLostLevelAtSpeedDescendsAndDisarms) {
  expect_safe_descent(fly(kImu, 0.0, 10.0, kFlightS), true);
}

TEST(FailsafeClosedLoop, EstimateLostLevelAtSpeedDescendsAndDisarms) {
  expect_safe_descent(fly(kEstimate, 0.0, 10.0, kFlightS), true);
}

TEST(FailsafeClosedLoop, ImuLostAt30DegreesBankLevelsDescendsAndDisarms) {
  expect_safe_descent(fly(kImu, kBank, 10.0, kFlightS), true);
}

TEST(FailsafeClosedLoop, EstimateLostAt30DegreesBankLevelsOnTheGyroDescendsAndDisarms) {
  expect_safe_descent(fly(kEstimate, kBank, 10.0, kFlightS), true);
}

TEST(FailsafeClosedLoop, BothLostAt30DegreesBankGivesEqualMotorsNeverClimbsNorSpins) {
  const Flight f = fly(kImu | kEstimate, kBank, 10.0, kFlightS);
  EXPECT_TRUE(f.motors_equal_without_feedback);
  EXPECT_LE(f.max_climb_m, kMaxClimbM);
  EXPECT_LE(f.max_rotation_rad, kMaxRotationRad);
  EXPECT_GT(f.motors_off_s, 0.0);
}

TEST(FailsafeClosedLoop, DescentCollectiveDerivesFromTheConfiguredHover) {
  cfn::fc::Config config;
  const Q16 base = cfn::fc::failsafe_collective(config);
  EXPECT_LT(base, config.pilots.pid1.hover_throttle);
  config.pilots.pid1.hover_throttle = Q16::from_milli(400);
  EXPECT_EQ(cfn::fc::failsafe_collective(config), Q16::from_milli(400) * config.failsafe_descent_ratio);
  EXPECT_NE(cfn::fc::failsafe_collective(config), base);
}

}  // namespace
