// Angle-mode attitude controller: stick signs reach the right motors, the angle loop levels,
// limits are the configured parameters.
#include <gtest/gtest.h>

#include <cstdint>

#include "firmware/core/control/attitude.hpp"
#include "firmware/core/math/quat.hpp"
#include "tests/firmware/core/q16_testing.hpp"

using cfn::ctl::AttitudeConfig;
using cfn::ctl::AttitudeController;
using cfn::ctl::AttitudeOutput;
using cfn::ctl::Sticks;
using cfn::fx::Q16;
using cfn::math::Euler;
using cfn::math::Quat;
using cfn::math::Vec3;
using cfn::testing::kLsb;
using cfn::testing::d;

namespace {
const Q16 kDt = Q16::from_ratio(1, 500);
const Q16 kHalf = Q16::from_ratio(1, 2);
const Vec3 kStill{};

AttitudeOutput one_step(const Sticks& s, const Quat& att = Quat::identity(), const Vec3& gyro = kStill) {
  AttitudeController c(cfn::ctl::default_attitude_config());
  return c.update(s, att, gyro, kDt);
}
Quat tilted(int roll_milli, int pitch_milli) {
  return cfn::math::from_euler(Euler{Q16::from_milli(roll_milli), Q16::from_milli(pitch_milli), Q16::zero()});
}
}  // namespace

TEST(Attitude, PositiveAileronThrustsLeftMotors) {
  const AttitudeOutput o = one_step(Sticks{kHalf, Q16::from_milli(500), Q16::zero(), Q16::zero()});
  EXPECT_GT(o.torque.roll, Q16::zero());
  EXPECT_GT(o.mix.motors[0], o.mix.motors[1]);
  EXPECT_GT(o.mix.motors[3], o.mix.motors[2]);
}

TEST(Attitude, PositiveElevatorThrustsRearMotors) {
  const AttitudeOutput o = one_step(Sticks{kHalf, Q16::zero(), Q16::from_milli(500), Q16::zero()});
  EXPECT_GT(o.torque.pitch, Q16::zero());
  EXPECT_GT(o.mix.motors[2], o.mix.motors[1]);
  EXPECT_GT(o.mix.motors[3], o.mix.motors[0]);
}

TEST(Attitude, PositiveRudderThrustsClockwiseMotors) {
  const AttitudeOutput o = one_step(Sticks{kHalf, Q16::zero(), Q16::zero(), Q16::from_milli(500)});
  EXPECT_GT(o.torque.yaw, Q16::zero());
  EXPECT_GT(o.mix.motors[0], o.mix.motors[1]);
  EXPECT_GT(o.mix.motors[2], o.mix.motors[3]);
}

TEST(Attitude, CentredSticksLevelARolledVehicle) {
  // Rolled right by 0.3 rad with centred sticks: command a roll-left torque (left motors lower).
  const AttitudeOutput o = one_step(Sticks{kHalf, Q16::zero(), Q16::zero(), Q16::zero()}, tilted(300, 0));
  EXPECT_LT(o.setpoint.rate_rad_s.x, Q16::zero());
  EXPECT_LT(o.torque.roll, Q16::zero());
  EXPECT_LT(o.mix.motors[0], o.mix.motors[1]);
  // Pitched nose down: command nose up (front motors higher).
  const AttitudeOutput p = one_step(Sticks{kHalf, Q16::zero(), Q16::zero(), Q16::zero()}, tilted(0, 300));
  EXPECT_LT(p.torque.pitch, Q16::zero());
  EXPECT_GT(p.mix.motors[0], p.mix.motors[3]);
}

TEST(Attitude, HeldAtTheSetpointAngleNeedsNoCorrection) {
  // Full right stick with the vehicle already at max_angle: no roll rate is requested.
  const AttitudeConfig cfg = cfn::ctl::default_attitude_config();
  const Quat at_max = cfn::math::from_euler(Euler{cfg.max_angle_rad, Q16::zero(), Q16::zero()});
  const AttitudeOutput o = one_step(Sticks{kHalf, Q16::one(), Q16::zero(), Q16::zero()}, at_max);
  EXPECT_NEAR(d(o.setpoint.roll_rad), d(cfg.max_angle_rad), kLsb);
  EXPECT_NEAR(d(o.setpoint.rate_rad_s.x), 0.0, 0.01);
}

TEST(Attitude, StickLimitsAreTheConfiguredParameters) {
  AttitudeConfig cfg = cfn::ctl::default_attitude_config();
  cfg.max_angle_rad = Q16::from_milli(400);
  cfg.max_yaw_rate_rad_s = Q16::from_int(2);
  AttitudeController c(cfg);
  // Over-range sticks are clamped to 1 first.
  const AttitudeOutput o = c.update(Sticks{kHalf, Q16::from_int(3), -Q16::from_int(3), Q16::from_int(3)},
                                    Quat::identity(), kStill, kDt);
  EXPECT_EQ(o.setpoint.roll_rad, Q16::from_milli(400));
  EXPECT_EQ(o.setpoint.pitch_rad, -Q16::from_milli(400));
  EXPECT_EQ(o.setpoint.rate_rad_s.z, Q16::from_int(2));
}

TEST(Attitude, RateLoopDampsMeasuredRotation) {
  // Level, centred sticks, but rolling right at 2 rad/s: the rate loop opposes it.
  const AttitudeOutput o = one_step(Sticks{kHalf, Q16::zero(), Q16::zero(), Q16::zero()}, Quat::identity(),
                                    Vec3{Q16::from_int(2), Q16::zero(), Q16::zero()});
  EXPECT_LT(o.torque.roll, Q16::zero());
}

TEST(Attitude, DefaultGainsSettleRollOnARigidBody) {
  // Closed loop on a one-axis rigid body (double, as the reference): roll torque =
  // arm * max_thrust * (m0 - m1 - m2 + m3), a 5-inch quad: 0.085 m, 8 N per motor, I = 0.003 kg m^2.
  // Half right stick must settle at half the max angle without a large overshoot.
  constexpr double kArmM = 0.085, kMaxThrustN = 8.0, kInertia = 0.003, kStep = 0.002;
  const AttitudeConfig cfg = cfn::ctl::default_attitude_config();
  AttitudeController c(cfg);
  double roll = 0.0, rate = 0.0, peak = 0.0;
  for (int k = 0; k < 1000; ++k) {  // 2 s
    const Quat att = cfn::math::from_euler(
        Euler{Q16::from_raw(static_cast<std::int32_t>(roll * 65536.0)), Q16::zero(), Q16::zero()});
    const Vec3 gyro{Q16::from_raw(static_cast<std::int32_t>(rate * 65536.0)), Q16::zero(), Q16::zero()};
    const AttitudeOutput o = c.update(Sticks{kHalf, kHalf, Q16::zero(), Q16::zero()}, att, gyro, kDt);
    const double u = d(o.mix.motors[0]) - d(o.mix.motors[1]) - d(o.mix.motors[2]) + d(o.mix.motors[3]);
    rate += kArmM * kMaxThrustN * u / kInertia * kStep;
    roll += rate * kStep;
    peak = roll > peak ? roll : peak;
  }
  const double target = 0.5 * d(cfg.max_angle_rad);
  EXPECT_NEAR(roll, target, 0.01) << "final roll " << roll;
  EXPECT_LT(peak, 1.25 * target) << "peak roll " << peak;
  EXPECT_NEAR(rate, 0.0, 0.05);
}
