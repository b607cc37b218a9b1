#include "firmware/core/control/pid.hpp"

#include <cstdint>

#include "firmware/core/math/scalar.hpp"

namespace cfn::ctl {

using fx::Q16;

namespace {

// ki * e * dt in Q32. At 500 Hz a small error gives increments below one Q16 LSB (0.5 * 0.01 *
// 0.002 = 1e-5), so the integral keeps 16 extra bits. Intermediate bounds keep the product in
// 64 bits: |ki * e| <= 2^14 and dt <= 16 s.
std::int64_t integral_increment_q32(Q16 ki, Q16 error, Q16 dt_s) {
  constexpr std::int64_t kKeLimitQ24 = std::int64_t{1} << 38;
  constexpr std::int64_t kDtLimitRaw = std::int64_t{1} << 20;
  std::int64_t ke_q24 = fx::detail::round_shift(static_cast<std::int64_t>(ki.raw()) * error.raw(), 8);
  if (ke_q24 > kKeLimitQ24) ke_q24 = kKeLimitQ24;
  if (ke_q24 < -kKeLimitQ24) ke_q24 = -kKeLimitQ24;
  const std::int64_t dt_raw = dt_s.raw() > kDtLimitRaw ? kDtLimitRaw : dt_s.raw();
  return fx::detail::round_shift(ke_q24 * dt_raw, 8);  // Q24 * Q16 = Q40 -> Q32
}

}  // namespace

Q16 Pid::update(Q16 setpoint, Q16 measurement, Q16 dt_s) {
  if (dt_s <= Q16::zero()) return output_;
  const Q16 error = setpoint - measurement;

  if (has_last_measurement_) {
    const Q16 raw_derivative = -((measurement - last_measurement_) / dt_s);
    if (gains_.derivative_cutoff_hz > Q16::zero()) {
      const Q16 w_dt = math::kTwoPi * gains_.derivative_cutoff_hz * dt_s;
      const Q16 alpha = w_dt / (Q16::one() + w_dt);
      derivative_ += alpha * (raw_derivative - derivative_);
    } else {
      derivative_ = raw_derivative;
    }
  }
  last_measurement_ = measurement;
  has_last_measurement_ = true;

  const Q16 limit = fx::abs(gains_.output_limit);  // limits are magnitudes
  const Q16 proportional_and_derivative = gains_.kp * error + gains_.kd * derivative_;
  // Conditional integration: only integrate when it does not drive a saturated output deeper.
  const Q16 unclamped = proportional_and_derivative + integral_;
  const bool saturated_high = unclamped >= limit && error > Q16::zero();
  const bool saturated_low = unclamped <= -limit && error < Q16::zero();
  if (!saturated_high && !saturated_low) {
    integral_q32_ += integral_increment_q32(gains_.ki, error, dt_s);
    const std::int64_t bound = static_cast<std::int64_t>(fx::abs(gains_.integral_limit).raw()) * 65536;
    if (integral_q32_ > bound) integral_q32_ = bound;
    if (integral_q32_ < -bound) integral_q32_ = -bound;
    integral_ = Q16::from_raw(fx::detail::saturate_i32(fx::detail::round_shift(integral_q32_, 16)));
  }
  output_ = fx::clamp(proportional_and_derivative + integral_, -limit, limit);
  return output_;
}

void Pid::reset() {
  integral_ = Q16::zero();
  integral_q32_ = 0;
  derivative_ = Q16::zero();
  last_measurement_ = Q16::zero();
  output_ = Q16::zero();
  has_last_measurement_ = false;
}

}  // namespace cfn::ctl
