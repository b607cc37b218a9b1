// Quad-X mixer: motor order and torque signs, saturation keeps the torque sign, collective shift.
#include <gtest/gtest.h>

#include "firmware/core/control/mixer.hpp"
#include "tests/firmware/core/q16_testing.hpp"

using cfn::ctl::mix_quad_x;
using cfn::ctl::MixerResult;
using cfn::ctl::TorqueDemand;
using cfn::fx::Q16;
using cfn::testing::kLsb;
using cfn::testing::d;

namespace {
// Torques the four motor commands produce, in the mixer's normalised units (sum of signed terms).
double roll_of(const MixerResult& r) { return d(r.motors[0]) - d(r.motors[1]) - d(r.motors[2]) + d(r.motors[3]); }
double pitch_of(const MixerResult& r) { return -d(r.motors[0]) - d(r.motors[1]) + d(r.motors[2]) + d(r.motors[3]); }
double yaw_of(const MixerResult& r) { return d(r.motors[0]) - d(r.motors[1]) + d(r.motors[2]) - d(r.motors[3]); }
const Q16 kHalf = Q16::from_ratio(1, 2);
}  // namespace

TEST(Mixer, CollectiveAloneIsEqualOnAllMotors) {
  const MixerResult r = mix_quad_x(Q16::from_milli(400), TorqueDemand{});
  for (const Q16 m : r.motors) EXPECT_EQ(m, Q16::from_milli(400));
  EXPECT_FALSE(r.torque_saturated);
  EXPECT_FALSE(r.collective_shifted);
}

TEST(Mixer, RollRightRaisesLeftMotors) {
  const MixerResult r = mix_quad_x(kHalf, TorqueDemand{Q16::from_milli(100), Q16::zero(), Q16::zero()});
  EXPECT_GT(r.motors[0], r.motors[1]);  // front-left > front-right
  EXPECT_GT(r.motors[3], r.motors[2]);  // rear-left > rear-right
  EXPECT_EQ(r.motors[0], r.motors[3]);
}

TEST(Mixer, NoseDownRaisesRearMotors) {
  const MixerResult r = mix_quad_x(kHalf, TorqueDemand{Q16::zero(), Q16::from_milli(100), Q16::zero()});
  EXPECT_GT(r.motors[2], r.motors[1]);
  EXPECT_GT(r.motors[3], r.motors[0]);
}

TEST(Mixer, YawLeftRaisesClockwiseMotors) {
  const MixerResult r = mix_quad_x(kHalf, TorqueDemand{Q16::zero(), Q16::zero(), Q16::from_milli(100)});
  EXPECT_GT(r.motors[0], r.motors[1]);
  EXPECT_GT(r.motors[2], r.motors[3]);
}

TEST(Mixer, SaturationScalesTorquesKeepingTheirSigns) {
  // Spread 2 * (0.8 + 0.6 + 0.3) = 3.4 > 1: scaled by 1/3.4, signs and ratios survive.
  const TorqueDemand t{Q16::from_milli(800), Q16::from_milli(-600), Q16::from_milli(300)};
  const MixerResult r = mix_quad_x(Q16::from_milli(900), t);
  EXPECT_TRUE(r.torque_saturated);
  for (const Q16 m : r.motors) {
    EXPECT_GE(m, Q16::zero());
    EXPECT_LE(m, Q16::one());
  }
  EXPECT_GT(roll_of(r), 0.0);
  EXPECT_LT(pitch_of(r), 0.0);
  EXPECT_GT(yaw_of(r), 0.0);
  EXPECT_NEAR(roll_of(r) / pitch_of(r), 800.0 / -600.0, 1e-3);
  // The full motor range is used: spread exactly 1.
  double lo = 1.0, hi = 0.0;
  for (const Q16 m : r.motors) {
    lo = d(m) < lo ? d(m) : lo;
    hi = d(m) > hi ? d(m) : hi;
  }
  EXPECT_NEAR(hi - lo, 1.0, 4 * kLsb);
}

TEST(Mixer, CollectiveGivesWayAtFullThrottle) {
  // T = 1 with a roll demand: the collective is shifted down so the left motors can be above the
  // right ones; the roll torque is delivered in full (no scaling needed, spread 0.4).
  const MixerResult r = mix_quad_x(Q16::one(), TorqueDemand{Q16::from_milli(200), Q16::zero(), Q16::zero()});
  EXPECT_TRUE(r.collective_shifted);
  EXPECT_FALSE(r.torque_saturated);
  EXPECT_NEAR(roll_of(r), 4 * 0.2, 4 * kLsb);
  EXPECT_EQ(r.motors[0], Q16::one());
  EXPECT_NEAR(d(r.collective_applied), 0.8, kLsb);
}

TEST(Mixer, CollectiveGivesWayAtZeroThrottle) {
  const MixerResult r = mix_quad_x(Q16::zero(), TorqueDemand{Q16::zero(), Q16::from_milli(-150), Q16::zero()});
  EXPECT_TRUE(r.collective_shifted);
  EXPECT_NEAR(pitch_of(r), 4 * -0.15, 4 * kLsb);
  EXPECT_EQ(r.motors[2], Q16::zero());
}
