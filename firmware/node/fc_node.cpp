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
      fc_(with_networks(config, cfn_pilot_)) {}

void FcNode::on_message(const proto::Imu& msg) {
  input_.imu_fresh = true;
  input_.imu.gyro_rad_s = vec_of(msg.gyro_q16);
  input_.imu.accel_m_s2 = vec_of(msg.accel_q16);
}

void FcNode::on_message(const proto::StateEstimate& msg) {
  input_.estimate_fresh = true;
  input_.estimate.attitude = {fx::Q16::from_raw(msg.attitude_q16[0]),
                              fx::Q16::from_raw(msg.attitude_q16[1]),
                              fx::Q16::from_raw(msg.attitude_q16[2]),
                              fx::Q16::from_raw(msg.attitude_q16[3])};
  input_.estimate.velocity_body_m_s = vec_of(msg.velocity_body_q16);
}

void FcNode::on_message(const proto::GroundTruthWaypoints& msg) {
  if (mode_.waypoint_source != proto::WaypointSource::GroundTruth) return;
  input_.waypoints_fresh = true;
  for (std::size_t i = 0; i < proto::kWaypointCount; ++i)
    input_.waypoints.body_m[i] = vec_of(msg.points_q16[i]);
}

void FcNode::on_message(const proto::CameraFrame& msg) {
  camera_ = msg;
  camera_fresh_ = true;
}

void FcNode::on_message(const proto::ModeCommand& msg) {
  if (msg.arm && !mode_.arm) node_flags_ = 0;  // re-arming clears the latched clock-loss flag
  mode_ = msg;
}

const Answer& FcNode::on_clock(const proto::ClockTick& tick) {
  if (has_clock_) {
    if (tick.time_us > last_tick_.time_us + kClockLossLimitUs) node_flags_ |= proto::kFailsafeClockLost;
    const std::uint32_t expected = last_tick_.step + 1U;
    if (tick.step != expected) missed_steps_ += tick.step - expected;
  }
  has_clock_ = true;
  last_tick_ = tick;
  uptime_us_ = tick.time_us;

  if (camera_fresh_ && mode_.waypoint_source == proto::WaypointSource::Perception) {
    std::int32_t w[spec::kWaypointValues];
    if (perception_.infer(camera_.pixels.data(), w) == nn::Status::Ok) {
      for (std::size_t i = 0; i < proto::kWaypointCount; ++i)
        input_.waypoints.body_m[i] = {fx::Q16::from_raw(w[3 * i]), fx::Q16::from_raw(w[3 * i + 1]),
                                      fx::Q16::from_raw(w[3 * i + 2])};
      input_.waypoints_fresh = true;
    } else {
      ++perception_errors_;  // the waypoints go stale and the core's waypoint failsafe acts
    }
  }

  input_.time_us = static_cast<std::uint32_t>(tick.time_us);  // the core's counter wraps safely
  input_.mode = mode_of(mode_);
  input_.arm = mode_.arm;
  const fc::Output out = fc_.step(input_);
  input_.imu_fresh = false;
  input_.estimate_fresh = false;
  input_.waypoints_fresh = false;
  camera_fresh_ = false;

  answer_.core = out.telemetry;
  answer_.motors.step_echo = tick.step;
  for (std::size_t i = 0; i < out.motors.size(); ++i) answer_.motors.motor_q16[i] = out.motors[i].raw();

  answer_.telemetry_due = (steps_ % kTelemetryDivider) == 0U;
  proto::PilotTelemetry& t = answer_.telemetry;
  t.step = tick.step;
  t.mode = flight_mode_of(out.telemetry);
  t.pilot = mode_.pilot;
  t.waypoint_source = mode_.waypoint_source;
  t.taer_q16 = {out.telemetry.sticks.throttle.raw(), out.telemetry.sticks.aileron.raw(),
                out.telemetry.sticks.elevator.raw(), out.telemetry.sticks.rudder.raw()};
  for (std::size_t i = 0; i < proto::kWaypointCount; ++i)
    t.predicted_waypoints_q16[i] = raw_of(input_.waypoints.body_m[i]);
  ++steps_;
  return answer_;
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
  return s;
}

}  // namespace cfn::node
