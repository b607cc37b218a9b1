#include "firmware/core/fc/flight_controller.hpp"

namespace cfn::fc {

using fx::Q16;

namespace {

// raw * num / den, rounded to nearest (den > 0), saturated to int32.
std::int32_t scale_raw(std::int32_t raw, std::int64_t num, std::int64_t den) {
  const std::int64_t p = static_cast<std::int64_t>(raw) * num;
  const std::int64_t q = (p >= 0 ? p + den / 2 : p - den / 2) / den;
  return fx::detail::saturate_i32(q);
}

// Body rates that turn attitude a into b in gap_us: 2 vec(conj(a) (x) b) / dt (small angles).
math::Vec3 rates_between(const math::Quat& a, const math::Quat& b, std::uint32_t gap_us) {
  math::Quat d = math::multiply(math::conjugate(a), b);
  if (d.w < Q16::zero()) d = math::Quat{-d.w, -d.x, -d.y, -d.z};  // the short way round
  const std::int64_t num = 2000000;
  return math::Vec3{Q16::from_raw(scale_raw(d.x.raw(), num, gap_us)), Q16::from_raw(scale_raw(d.y.raw(), num, gap_us)),
                    Q16::from_raw(scale_raw(d.z.raw(), num, gap_us))};
}

// q (x) [1, w dt / 2], normalised: one gyro step of dead reckoning (w in body axes).
math::Quat propagate(const math::Quat& q, const math::Vec3& w, std::uint32_t step_us) {
  const math::Quat half{Q16::one(), Q16::from_raw(scale_raw(w.x.raw(), step_us, 2000000)),
                        Q16::from_raw(scale_raw(w.y.raw(), step_us, 2000000)),
                        Q16::from_raw(scale_raw(w.z.raw(), step_us, 2000000))};
  return math::normalized(math::multiply(q, half));
}

}  // namespace

Q16 failsafe_collective(const Config& config) {
  return fx::clamp(config.pilots.pid1.hover_throttle * config.failsafe_descent_ratio, Q16::zero(), Q16::one());
}

FlightController::FlightController(const Config& config) : config_(config), attitude_(config.attitude) {}

Output FlightController::disarmed_output(Telemetry telemetry) {
  attitude_.reset();
  in_failsafe_ = false;
  telemetry.mode_active = Mode::Disarmed;
  telemetry.armed = false;
  telemetry.sticks = Sticks{};
  Output out{};
  out.telemetry = telemetry;
  return out;  // motors value-initialised to 0
}

Sticks FlightController::pilot_sticks(Mode mode, Telemetry& telemetry) {
  pilot::PilotInput input{};
  input.waypoints_body_m = waypoints_.body_m;
  input.attitude = estimate_.attitude;
  input.velocity_body_m_s = estimate_.velocity_body_m_s;

  if (telemetry.waypoints_age_us > config_.waypoint_stale_limit_us) {
    telemetry.failsafe_flags |= kFlagWaypointsStale;
    return Sticks{config_.pilots.pid1.hover_throttle, Q16::zero(), Q16::zero(), Q16::zero()};
  }
  pilot::PilotId id = pilot::PilotId::Pid1;
  if (mode == Mode::Pid2) id = pilot::PilotId::Pid2;
  if (mode == Mode::Cfn) id = pilot::PilotId::Cfn;
  Sticks sticks{};
  if (pilot::pilot_for(id)(config_.pilots, input, sticks) == pilot::PilotStatus::Ok) {
    telemetry.mode_active = mode;
    return sticks;
  }
  // Only the network slot can be unavailable: fly the conservative pilot instead and say so.
  telemetry.failsafe_flags |= kFlagCfnUnavailable;
  ++cfn_fallback_count_;
  telemetry.mode_active = Mode::Pid1;
  pilot::pilot_for(pilot::PilotId::Pid1)(config_.pilots, input, sticks);
  return sticks;
}

void FlightController::update_attitude(const Input& input, std::uint32_t estimate_gap_us, std::uint32_t step_us) {
  if (input.estimate_fresh) {
    if (estimate_gap_us != kNeverUs && estimate_gap_us > 0 && estimate_gap_us <= config_.max_step_us) {
      estimate_rate_ = rates_between(attitude_estimate_, input.estimate.attitude, estimate_gap_us);
    } else {
      estimate_rate_ = math::Vec3{};
    }
    attitude_estimate_ = input.estimate.attitude;
  } else if (input.imu_fresh) {
    attitude_estimate_ = propagate(attitude_estimate_, input.imu.gyro_rad_s, step_us);
  }
}

Output FlightController::step(const Input& input) {
  const std::uint32_t now = input.time_us;
  std::uint32_t step_us = config_.nominal_step_us;
  if (has_last_step_) {
    const std::uint32_t delta = now - last_step_us_;  // modulo 2^32: wrap-safe
    step_us = delta > config_.max_step_us ? config_.nominal_step_us : delta;
  }
  has_last_step_ = true;
  last_step_us_ = now;
  ++step_count_;

  if (input.imu_fresh) {
    imu_ = input.imu;
    imu_age_ = Freshness{true, now};
  }
  const std::uint32_t estimate_gap_us = estimate_age_.age(now);
  if (input.estimate_fresh) {
    estimate_ = input.estimate;
    estimate_age_ = Freshness{true, now};
  }
  update_attitude(input, estimate_gap_us, step_us);
  if (input.waypoints_fresh) {
    waypoints_ = input.waypoints;
    waypoints_age_ = Freshness{true, now};
  }

  Telemetry telemetry{};
  telemetry.mode_requested = input.mode;
  telemetry.imu_age_us = imu_age_.age(now);
  telemetry.estimate_age_us = estimate_age_.age(now);
  telemetry.waypoints_age_us = waypoints_age_.age(now);
  telemetry.step_us = step_us;
  telemetry.step_count = step_count_;

  const bool imu_stale = telemetry.imu_age_us > config_.stale_limit_us;
  const bool estimate_stale = telemetry.estimate_age_us > config_.stale_limit_us;
  if (imu_stale) telemetry.failsafe_flags |= kFlagImuStale;
  if (estimate_stale) telemetry.failsafe_flags |= kFlagEstimateStale;

  if (!input.arm) failsafe_disarm_latched_ = false;  // releasing the arm switch clears the latch
  auto finish_counters = [this](Telemetry& t) {
    if (failsafe_disarm_latched_) t.failsafe_flags |= kFlagFailsafeDisarmed;
    t.failsafe_count = failsafe_count_;
    t.failsafe_disarm_count = failsafe_disarm_count_;
    t.cfn_fallback_count = cfn_fallback_count_;
  };

  if (!input.arm || input.mode == Mode::Disarmed || failsafe_disarm_latched_) {
    finish_counters(telemetry);
    return disarmed_output(telemetry);
  }

  Sticks sticks{};
  const bool imu_usable = !imu_stale;
  const bool attitude_usable = !estimate_stale || imu_usable;  // estimate, or dead reckoning
  if (imu_stale || estimate_stale) {
    if (!in_failsafe_) {
      in_failsafe_ = true;
      failsafe_since_us_ = now;
      ++failsafe_count_;
    }
    if (now - failsafe_since_us_ >= config_.failsafe_disarm_after_us) {
      failsafe_disarm_latched_ = true;
      ++failsafe_disarm_count_;
      finish_counters(telemetry);
      return disarmed_output(telemetry);
    }
    telemetry.failsafe_flags |= kFlagFailsafe;
    telemetry.mode_active = input.mode;
    sticks = Sticks{failsafe_collective(config_), Q16::zero(), Q16::zero(), Q16::zero()};
    if (!attitude_usable) {
      // Neither gyro nor estimate: no feedback to close any loop on. Equal motors, no torque.
      attitude_.reset();
      telemetry.armed = true;
      telemetry.sticks = sticks;
      telemetry.collective_applied = sticks.throttle;
      finish_counters(telemetry);
      Output out{};
      out.motors = ctl::mix_quad_x(sticks.throttle, ctl::TorqueDemand{}).motors;
      out.telemetry = telemetry;
      return out;
    }
  } else {
    in_failsafe_ = false;
    telemetry.mode_active = input.mode;
    switch (input.mode) {
      case Mode::Manual:
        sticks = input.manual;
        break;
      case Mode::Pid1:
      case Mode::Pid2:
      case Mode::Cfn:
        sticks = pilot_sticks(input.mode, telemetry);
        break;
      case Mode::Disarmed:
        break;  // handled above
    }
  }

  const Q16 dt_s = Q16::from_ratio(static_cast<std::int32_t>(step_us), 1000000);
  const math::Vec3 rates = imu_usable ? imu_.gyro_rad_s : estimate_rate_;
  const ctl::AttitudeOutput control = attitude_.update(sticks, attitude_estimate_, rates, dt_s);
  if (control.mix.torque_saturated) telemetry.failsafe_flags |= kFlagMixerSaturated;
  telemetry.armed = true;
  telemetry.sticks = ctl::clamp_sticks(sticks);
  telemetry.torque = control.torque;
  telemetry.collective_applied = control.mix.collective_applied;
  finish_counters(telemetry);

  Output out{};
  out.motors = control.mix.motors;
  out.telemetry = telemetry;
  return out;
}

}  // namespace cfn::fc
