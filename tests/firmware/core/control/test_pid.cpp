// Pid: proportional action, integral anti-windup, derivative on measurement (no set-point kick),
// derivative low-pass, output limits, dt handling.
#include <gtest/gtest.h>

#include <cstdint>

#include "firmware/core/control/pid.hpp"
#include "tests/firmware/core/q16_testing.hpp"

using cfn::ctl::Pid;
using cfn::ctl::PidGains;
using cfn::fx::Q16;
using cfn::testing::kLsb;
using cfn::testing::d;

namespace {
const Q16 kDt = Q16::from_ratio(1, 500);  // the 500 Hz step

PidGains gains(int kp_milli, int ki_milli, int kd_milli, int i_limit_milli, int out_limit_milli, int cutoff_hz) {
  return PidGains{Q16::from_milli(kp_milli), Q16::from_milli(ki_milli), Q16::from_milli(kd_milli),
                  Q16::from_milli(i_limit_milli), Q16::from_milli(out_limit_milli), Q16::from_int(cutoff_hz)};
}
}  // namespace

TEST(Pid, ProportionalOnlyIsGainTimesError) {
  Pid pid(gains(2000, 0, 0, 0, 10000, 0));
  EXPECT_NEAR(d(pid.update(Q16::from_milli(1500), Q16::from_milli(500), kDt)), 2.0, 2 * kLsb);
  EXPECT_NEAR(d(pid.update(Q16::from_milli(-500), Q16::from_milli(500), kDt)), -2.0, 2 * kLsb);
}

TEST(Pid, OutputIsClampedToItsLimit) {
  Pid pid(gains(10000, 0, 0, 0, 500, 0));
  EXPECT_EQ(pid.update(Q16::from_int(5), Q16::zero(), kDt), Q16::from_milli(500));
  EXPECT_EQ(pid.update(Q16::from_int(-5), Q16::zero(), kDt), -Q16::from_milli(500));
}

TEST(Pid, IntegralAccumulatesSmallErrorsAt500Hz) {
  // ki * e * dt = 0.5 * 0.01 * 0.002 = 1e-5 per step: below one Q16 LSB, must still add up.
  Pid pid(gains(0, 500, 0, 1000, 1000, 0));
  for (int i = 0; i < 500; ++i) pid.update(Q16::from_milli(10), Q16::zero(), kDt);
  EXPECT_NEAR(d(pid.integral()), 0.5 * 0.01 * 1.0, 1e-4);
}

TEST(Pid, IntegralIsClampedAntiWindup) {
  // A large persistent error for 10 s: the integral stops at its limit, not at ki*e*t = 50.
  Pid pid(gains(0, 1000, 0, 300, 10000, 0));
  for (int i = 0; i < 5000; ++i) pid.update(Q16::from_int(10), Q16::zero(), kDt);
  EXPECT_EQ(pid.integral(), Q16::from_milli(300));
  for (int i = 0; i < 5000; ++i) pid.update(Q16::from_int(-10), Q16::zero(), kDt);
  EXPECT_EQ(pid.integral(), -Q16::from_milli(300));
}

TEST(Pid, IntegralFreezesWhileOutputSaturates) {
  // Output limit 1, P alone saturates it: the integral must not wind up toward its (larger) limit,
  // so the output leaves saturation as soon as the error reverses.
  Pid pid(gains(5000, 1000, 0, 5000, 1000, 0));
  for (int i = 0; i < 2000; ++i) pid.update(Q16::from_int(2), Q16::zero(), kDt);
  EXPECT_LT(d(pid.integral()), 0.05);
  const Q16 out = pid.update(Q16::from_milli(-100), Q16::zero(), kDt);
  EXPECT_LT(d(out), 0.0) << "output after reversal: " << d(out);
}

TEST(Pid, NoDerivativeKickOnSetpointStep) {
  Pid pid(gains(0, 0, 1000, 0, 100000, 0));
  pid.update(Q16::zero(), Q16::zero(), kDt);
  pid.update(Q16::zero(), Q16::zero(), kDt);
  // The set-point jumps by 1 while the measurement stays: D must stay 0.
  EXPECT_EQ(pid.update(Q16::one(), Q16::zero(), kDt), Q16::zero());
  EXPECT_EQ(pid.derivative(), Q16::zero());
}

TEST(Pid, DerivativeOpposesMeasurementChange) {
  // Measurement rises 0.002 per 2 ms step = 1 /s; unfiltered D = -kd * 1 = -0.1.
  Pid pid(gains(0, 0, 100, 0, 100000, 0));
  Q16 m = Q16::zero();
  Q16 out;
  for (int i = 0; i < 10; ++i) {
    out = pid.update(Q16::zero(), m, kDt);
    m += Q16::from_milli(2);
  }
  EXPECT_NEAR(d(out), -0.1, 2e-3);
}

TEST(Pid, DerivativeLowPassSmoothsAStep) {
  // Unfiltered, one measurement step of 0.01 gives raw derivative -5 /s at once; with a 20 Hz
  // low-pass the first filtered value is alpha * -5 with alpha = w dt / (1 + w dt) ~ 0.2.
  Pid pid(gains(0, 0, 1000, 0, 100000, 20));
  pid.update(Q16::zero(), Q16::zero(), kDt);
  const double first = d(pid.update(Q16::zero(), Q16::from_milli(10), kDt));
  const double w_dt = 2 * 3.14159265358979 * 20 * 0.002;
  EXPECT_NEAR(first, -5.0 * w_dt / (1 + w_dt), 0.01);
  // Held measurement: the filtered derivative decays back toward 0 rather than jumping.
  const double second = d(pid.update(Q16::zero(), Q16::from_milli(10), kDt));
  EXPECT_LT(second, 0.0);
  EXPECT_GT(second, first);
}

TEST(Pid, NonPositiveDtChangesNothing) {
  Pid pid(gains(1000, 1000, 0, 1000, 1000, 0));
  const Q16 before = pid.update(Q16::from_milli(100), Q16::zero(), kDt);
  const Q16 integral = pid.integral();
  EXPECT_EQ(pid.update(Q16::from_int(5), Q16::zero(), Q16::zero()), before);
  EXPECT_EQ(pid.integral(), integral);
}

TEST(Pid, ResetClearsState) {
  Pid pid(gains(0, 1000, 1000, 1000, 1000, 0));
  for (int i = 0; i < 100; ++i) pid.update(Q16::one(), Q16::zero(), kDt);
  pid.reset();
  EXPECT_EQ(pid.integral(), Q16::zero());
  EXPECT_EQ(pid.output(), Q16::zero());
  // First update after reset has no derivative even though the measurement differs from before.
  pid.update(Q16::zero(), Q16::from_int(3), kDt);
  EXPECT_EQ(pid.derivative(), Q16::zero());
}
