#include "firmware/node/fc_node.hpp"

#include "firmware/weights/cfn_weights.h"
#include "firmware/weights/perception_weights.h"

namespace cfn::node {
namespace {

math::Vec3 vec_of(const proto::Vec3Q16& v) {
  return {fx::Q16::from_raw(v[0]), fx::Q16::from_raw(v[1]), fx::Q16::from_raw(v[2])};
}

proto::Vec3Q16 raw_of(const math::Vec3& v) { return {v.x.raw(), v.y.raw(), v.z.raw()}; }

fc::Mode mode_of(const proto::ModeCommand& m) {
  if (!m.arm) return fc::Mode::Disarmed;
  switch (m.pilot) {
    case proto::PilotKind::Pid1: return fc::Mode::Pid1;
    case proto::PilotKind::Pid2: return fc::Mode::Pid2;
    case proto::PilotKind::Cfn: return fc::Mode::Cfn;
  }
  return fc::Mode::Disarmed;
}

proto::FlightMode flight_mode_of(const fc::Telemetry& t) {
  if ((t.failsafe_flags & fc::kFlagFailsafe) != 0U) return proto::FlightMode::Failsafe;
  return t.armed ? proto::FlightMode::Armed : proto::FlightMode::Disarmed;
}

}  // namespace

fc::Config FcNode::with_networks(fc::Config config, CfnPilotState& cfn) {
  if (config.pilots.cfn.step == nullptr) config.pilots.cfn = cfn_pilot_link(cfn);
  return config;
}

FcNode::FcNode(const fc::Config& config, const Networks& networks)
    : cfn_pilot_(networks.cfn != nullptr ? *networks.cfn : weights::cfn_net::kModel),
      perception_(networks.perception != nullptr ? *networks.perception : weights::perception::kModel),
      filter_(networks.perception_filter),
      fc_(with_networks(config, cfn_pilot_)) {}

bool FcNode::hold(Held& held, std::uint32_t step) {
  if (has_clock_ && step <= last_tick_.step) {  // for a step already flown: a late copy
    ++stale_inputs_;
    return false;
  }
  held.have = true;
  held.step = step;
  return true;
}

void FcNode::on_message(const proto::Imu& msg) {
  if (!hold(imu_, msg.step)) return;
  input_.imu.gyro_rad_s = vec_of(msg.gyro_q16);
  input_.imu.accel_m_s2 = vec_of(msg.accel_q16);
}

void FcNode::on_message(const proto::StateEstimate& msg) {
  if (!hold(estimate_, msg.step)) return;
  input_.estimate.attitude = {fx::Q16::from_raw(msg.attitude_q16[0]),
                              fx::Q16::from_raw(msg.attitude_q16[1]),
                              fx::Q16::from_raw(msg.attitude_q16[2]),
                              fx::Q16::from_raw(msg.attitude_q16[3])};
  input_.estimate.velocity_body_m_s = vec_of(msg.velocity_body_q16);
}

void FcNode::on_message(const proto::GroundTruthWaypoints& msg) {
  // Held whatever the waypoint source: the mode in force at the tick decides whether it is used.
  if (!hold(waypoints_, msg.step)) return;
  for (std::size_t i = 0; i < proto::kWaypointCount; ++i) ground_truth_[i] = vec_of(msg.points_q16[i]);
}

void FcNode::on_message(const proto::CameraFrame& msg) {
  if (!hold(camera_held_, msg.step)) return;
  camera_ = msg;
}

void FcNode::on_message(const proto::ModeCommand& msg) {
  if (msg.end_of_run) {  // takes effect at once: no tick follows the end of a run
    run_ended_ = true;
    return;
  }
  if (!hold(mode_held_, msg.step)) return;
  next_mode_ = msg;
}

const Answer* FcNode::on_clock(const proto::ClockTick& tick) {
  if (has_clock_ && tick.step == last_tick_.step) {
    ++repeated_steps_;
    answer_.repeat = true;
    return &answer_;
  }
  if (has_clock_ && tick.step < last_tick_.step) {
    ++stale_steps_;
    return nullptr;
  }
  const auto missing = [&](std::uint8_t bit, const Held& h) {
    return (tick.inputs & bit) != 0U && !h.for_step(tick.step);
  };
  if (missing(proto::kTickHasImu, imu_) || missing(proto::kTickHasEstimate, estimate_) ||
      missing(proto::kTickHasWaypoints, waypoints_) || missing(proto::kTickHasCamera, camera_held_) ||
      missing(proto::kTickHasMode, mode_held_)) {
    ++incomplete_steps_;
    return nullptr;
  }

  if (has_clock_) {
    if (tick.time_us > last_tick_.time_us + kClockLossLimitUs) node_flags_ |= proto::kFailsafeClockLost;
    const std::uint32_t expected = last_tick_.step + 1U;
    if (tick.step != expected) missed_steps_ += tick.step - expected;  // tick.step > last here
  }
  const std::uint64_t step_us = has_clock_ ? tick.time_us - last_tick_.time_us : 0U;
  has_clock_ = true;
  last_tick_ = tick;
  uptime_us_ = tick.time_us;

  if (mode_held_.have && mode_held_.step <= tick.step) {
    if (next_mode_.arm && !mode_.arm) node_flags_ = 0;  // re-arming clears the latched clock-loss flag
    if (next_mode_.arm != mode_.arm || next_mode_.pilot != mode_.pilot ||
        next_mode_.waypoint_source != mode_.waypoint_source)
      filter_.reset();
    mode_ = next_mode_;
    mode_held_.have = false;
  }
  input_.imu_fresh = imu_.for_step(tick.step);
  input_.estimate_fresh = estimate_.for_step(tick.step);
  input_.waypoints_fresh = false;
  camera_fresh_ = camera_held_.for_step(tick.step);
  if (mode_.waypoint_source == proto::WaypointSource::GroundTruth && waypoints_.for_step(tick.step)) {
    input_.waypoints.body_m = ground_truth_;
    input_.waypoints_fresh = true;
  }

  if (mode_.waypoint_source == proto::WaypointSource::Perception) perceive(step_us, tick.time_us);

  input_.time_us = static_cast<std::uint32_t>(tick.time_us);  // the core's counter wraps safely
  input_.mode = mode_of(mode_);
  input_.arm = mode_.arm;
  const fc::Output out = fc_.step(input_);

  answer_.core = out.telemetry;
  answer_.motors.step_echo = tick.step;
  for (std::size_t i = 0; i < out.motors.size(); ++i) answer_.motors.motor_q16[i] = out.motors[i].raw();

  answer_.repeat = false;
  // By step number, so the host can tell which answers must carry telemetry.
  answer_.telemetry_due = (tick.step % kTelemetryDivider) == 0U;
  proto::PilotTelemetry& t = answer_.telemetry;
  t.step = tick.step;
  t.mode = flight_mode_of(out.telemetry);
  t.pilot = mode_.pilot;
  t.waypoint_source = mode_.waypoint_source;
  t.core_flags = static_cast<std::uint8_t>(out.telemetry.failsafe_flags & 0xFFU);
  t.taer_q16 = {out.telemetry.sticks.throttle.raw(), out.telemetry.sticks.aileron.raw(),
                out.telemetry.sticks.elevator.raw(), out.telemetry.sticks.rudder.raw()};
  for (std::size_t i = 0; i < proto::kWaypointCount; ++i)
    t.predicted_waypoints_q16[i] = raw_of(input_.waypoints.body_m[i]);
  ++steps_;
  return &answer_;
}

void FcNode::perceive(std::uint64_t step_us, std::uint64_t now_us) {
  const bool filtering = filter_.config().enabled;
  if (filtering && input_.estimate_fresh) {
    // A gap longer than the clock-loss limit is flown as that limit (the failsafe acts anyway).
    const std::uint64_t dt = step_us < kClockLossLimitUs ? step_us : kClockLossLimitUs;
    filter_.predict(input_.estimate.attitude, input_.estimate.velocity_body_m_s, static_cast<std::uint32_t>(dt));
  }
  if (camera_fresh_) {
    std::int32_t w[spec::kWaypointValues];
    if (perception_.infer(camera_.pixels.data(), w) == nn::Status::Ok) {
      pilot::WaypointSet measured{};
      for (std::size_t i = 0; i < proto::kWaypointCount; ++i)
        measured[i] = {fx::Q16::from_raw(w[3 * i]), fx::Q16::from_raw(w[3 * i + 1]), fx::Q16::from_raw(w[3 * i + 2])};
      if (filtering) {
        filter_.correct(measured, input_.estimate.attitude);
        last_frame_us_ = now_us;
      } else {
        input_.waypoints.body_m = measured;
        input_.waypoints_fresh = true;
      }
    } else {
      ++perception_errors_;  // the waypoints go stale and the core's waypoint failsafe acts
    }
  }
  if (filtering && filter_.has_estimate() && now_us - last_frame_us_ <= filter_.config().coast_limit_us) {
    input_.waypoints.body_m = filter_.body(input_.estimate.attitude);
    input_.waypoints_fresh = true;
  }
}

proto::FirmwareStatus FcNode::status() const {
  proto::FirmwareStatus s;
  s.uptime_us = uptime_us_;
  s.mode = flight_mode_of(answer_.core);
  s.pilot = mode_.pilot;
  std::uint16_t flags = node_flags_;
  if ((answer_.core.failsafe_flags & (fc::kFlagImuStale | fc::kFlagEstimateStale)) != 0U)
    flags = static_cast<std::uint16_t>(flags | proto::kFailsafeEstimateLost);
  s.failsafe_flags = flags;
  s.missed_steps = missed_steps_;
  s.stale_steps = stale_steps_;
  s.repeated_steps = repeated_steps_;
  s.incomplete_steps = incomplete_steps_;
  return s;
}

}  // namespace cfn::node
