// A small PID controller (PX4 src/lib/pid style: gains, limits, update(), nothing else).
//
//   output = kp * e + I + D,   e = setpoint - measurement
//   I     += ki * e * dt, clamped to [-integral_limit, integral_limit]; in addition the integral
//            is frozen while the output is saturated and e would push it further (clamping
//            anti-windup), so it never winds up beyond what the output can use.
//   D      = kd * low-pass(-d(measurement)/dt): derivative on the measurement, so a set-point
//            step gives no kick; first-order low-pass with cut-off derivative_cutoff_hz
//            (alpha = w dt / (1 + w dt), w = 2 pi fc; fc = 0 disables the filter).
//   output is clamped to [-output_limit, output_limit].
// Units: whatever the loop uses (e.g. rad in, rad/s out); dt in seconds (the integral treats
// dt > 16 s as 16 s and accumulates with 16 extra fraction bits). dt <= 0 returns the
// last output and changes no state. The first update after reset() has no derivative term.
#pragma once

#include <cstdint>

#include "firmware/core/math/fixed.hpp"

namespace cfn::ctl {

struct PidGains {
  fx::Q16 kp;
  fx::Q16 ki;
  fx::Q16 kd;
  fx::Q16 integral_limit;       // |I| bound, output units (a magnitude; the sign is ignored)
  fx::Q16 output_limit;         // |output| bound, output units (a magnitude)
  fx::Q16 derivative_cutoff_hz;  // low-pass of the D term; 0 = unfiltered
};

class Pid {
 public:
  explicit Pid(const PidGains& gains) : gains_(gains) {}

  fx::Q16 update(fx::Q16 setpoint, fx::Q16 measurement, fx::Q16 dt_s);
  void reset();

  fx::Q16 integral() const { return integral_; }
  fx::Q16 derivative() const { return derivative_; }
  fx::Q16 output() const { return output_; }
  const PidGains& gains() const { return gains_; }

 private:
  PidGains gains_;
  fx::Q16 integral_;
  std::int64_t integral_q32_ = 0;  // the integral with 16 extra fraction bits
  fx::Q16 derivative_;  // filtered -d(measurement)/dt
  fx::Q16 last_measurement_;
  fx::Q16 output_;
  bool has_last_measurement_ = false;
};

}  // namespace cfn::ctl
