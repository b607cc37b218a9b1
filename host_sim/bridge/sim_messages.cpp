#include "host_sim/bridge/sim_messages.hpp"

#include <cmath>
#include <limits>

namespace cfn::bridge {

std::int32_t to_q16(double v) {
  const double scaled = std::round(v * 65536.0);
  if (!(scaled < 2147483647.0)) return std::numeric_limits<std::int32_t>::max();  // also NaN
  if (scaled < -2147483648.0) return std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(scaled);
}

double from_q16(std::int32_t raw) { return raw / 65536.0; }

namespace {
proto::Vec3Q16 q16(const Eigen::Vector3d& v) { return {to_q16(v.x()), to_q16(v.y()), to_q16(v.z())}; }
}  // namespace

HostMessages messages_of(const FcRequest& r, uint32_t camera_frame_index) {
  HostMessages m;
  m.mode.arm = r.arm;
  m.mode.pilot = r.pilot;
  m.mode.waypoint_source = r.waypoint_source;
  m.mode.step = r.step;
  if (r.imu) {
    proto::Imu imu;
    imu.step = r.step;
    imu.gyro_q16 = q16(r.gyro_body_rad_s);
    imu.accel_q16 = q16(r.accel_body_m_s2);
    m.imu = imu;
  }
  if (r.estimate) {
    proto::StateEstimate e;
    e.step = r.step;
    const Eigen::Quaterniond q = r.attitude.normalized();
    e.attitude_q16 = {to_q16(q.w()), to_q16(q.x()), to_q16(q.y()), to_q16(q.z())};
    e.velocity_body_q16 = q16(r.velocity_body_m_s);
    m.estimate = e;
  }
  if (r.waypoints_body) {
    proto::GroundTruthWaypoints w;
    w.step = r.step;
    for (size_t i = 0; i < proto::kWaypointCount; ++i) w.points_q16[i] = q16((*r.waypoints_body)[i]);
    m.waypoints = w;
  }
  if (r.camera_frame != nullptr && r.camera_frame->size() == proto::kCameraPixels) {
    proto::CameraFrame c;
    c.step = r.step;
    c.frame_index = camera_frame_index;
    std::copy(r.camera_frame->begin(), r.camera_frame->end(), c.pixels.begin());
    m.camera = c;
  }
  m.clock.step = r.step;
  m.clock.time_us = r.time_us;
  // The link adds kTickHasMode when it sends the ModeCommand with this step.
  m.clock.inputs = static_cast<std::uint8_t>((m.imu ? proto::kTickHasImu : 0U) |
                                             (m.estimate ? proto::kTickHasEstimate : 0U) |
                                             (m.waypoints ? proto::kTickHasWaypoints : 0U) |
                                             (m.camera ? proto::kTickHasCamera : 0U));
  return m;
}

void apply(const proto::MotorCommand& motors, FcResponse& response) {
  for (size_t i = 0; i < 4; ++i) response.motors[i] = from_q16(motors.motor_q16[i]);
}

void apply(const proto::PilotTelemetry& t, FcResponse& response) {
  for (size_t i = 0; i < 4; ++i) response.sticks[i] = from_q16(t.taer_q16[i]);
  response.mode = static_cast<int>(t.mode);
  response.failsafe_flags = t.core_flags;
}

}  // namespace cfn::bridge
