#include "firmware/core/control/mixer.hpp"

namespace cfn::ctl {

using fx::Q16;

namespace {
// Per motor: roll, pitch, yaw signs (see the header table).
constexpr int kRollSign[kMotorCount] = {+1, -1, -1, +1};
constexpr int kPitchSign[kMotorCount] = {-1, -1, +1, +1};
constexpr int kYawSign[kMotorCount] = {+1, -1, +1, -1};

Q16 signed_term(int sign, Q16 v) { return sign > 0 ? v : -v; }
}  // namespace

MixerResult mix_quad_x(Q16 collective, const TorqueDemand& torque) {
  MixerResult result{};
  std::array<Q16, kMotorCount> differential{};
  for (int i = 0; i < kMotorCount; ++i) {
    differential[static_cast<std::size_t>(i)] = signed_term(kRollSign[i], torque.roll) +
                                                signed_term(kPitchSign[i], torque.pitch) +
                                                signed_term(kYawSign[i], torque.yaw);
  }
  auto spread_of = [](const std::array<Q16, kMotorCount>& d, Q16& lo, Q16& hi) {
    lo = d[0];
    hi = d[0];
    for (const Q16 v : d) {
      lo = fx::min(lo, v);
      hi = fx::max(hi, v);
    }
    return hi - lo;
  };
  Q16 lo;
  Q16 hi;
  const Q16 spread = spread_of(differential, lo, hi);
  result.torque_scale = Q16::one();
  if (spread > Q16::one()) {
    result.torque_saturated = true;
    result.torque_scale = Q16::one() / spread;
    for (Q16& d : differential) d = d * result.torque_scale;
    spread_of(differential, lo, hi);
  }
  // The window [-lo, 1 - hi] is non-empty because the spread is now <= 1 (+ rounding).
  const Q16 collective_min = -lo;
  const Q16 collective_max = Q16::one() - hi;
  Q16 applied = collective;
  if (applied < collective_min) applied = collective_min;
  if (applied > collective_max) applied = collective_max;
  result.collective_shifted = applied != collective;
  result.collective_applied = applied;
  for (std::size_t i = 0; i < result.motors.size(); ++i) {
    result.motors[i] = fx::clamp(applied + differential[i], Q16::zero(), Q16::one());
  }
  return result;
}

}  // namespace cfn::ctl
