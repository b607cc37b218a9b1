#include "firmware/core/control/attitude.hpp"

namespace cfn::ctl {

using fx::Q16;

AttitudeConfig default_attitude_config() {
  AttitudeConfig c{};
  c.max_angle_rad = Q16::from_milli(960);        // 55 deg: racing tilt
  c.max_yaw_rate_rad_s = Q16::from_milli(3490);  // 200 deg/s
  c.angle_kp = Q16::from_int(6);
  c.max_tilt_rate_rad_s = Q16::from_int(8);
  const PidGains rate{Q16::from_milli(80), Q16::from_milli(100), Q16::from_milli(2),
                      Q16::from_milli(200), Q16::from_milli(500), Q16::from_int(40)};
  c.roll_rate = rate;
  c.pitch_rate = rate;
  c.yaw_rate = PidGains{Q16::from_milli(150), Q16::from_milli(100), Q16::zero(), Q16::from_milli(200),
                        Q16::from_milli(300), Q16::zero()};
  return c;
}

AttitudeController::AttitudeController(const AttitudeConfig& config)
    : config_(config), roll_rate_(config.roll_rate), pitch_rate_(config.pitch_rate), yaw_rate_(config.yaw_rate) {}

AttitudeOutput AttitudeController::update(const Sticks& raw_sticks, const math::Quat& attitude,
                                          const math::Vec3& gyro_rad_s, Q16 dt_s) {
  const Sticks sticks = clamp_sticks(raw_sticks);
  const math::Euler euler = math::to_euler(attitude);
  AttitudeOutput out{};
  out.setpoint.roll_rad = sticks.aileron * config_.max_angle_rad;
  out.setpoint.pitch_rad = sticks.elevator * config_.max_angle_rad;
  const Q16 tilt_limit = config_.max_tilt_rate_rad_s;
  out.setpoint.rate_rad_s.x =
      fx::clamp(config_.angle_kp * (out.setpoint.roll_rad - euler.roll_rad), -tilt_limit, tilt_limit);
  out.setpoint.rate_rad_s.y =
      fx::clamp(config_.angle_kp * (out.setpoint.pitch_rad - euler.pitch_rad), -tilt_limit, tilt_limit);
  out.setpoint.rate_rad_s.z = sticks.rudder * config_.max_yaw_rate_rad_s;

  out.torque.roll = roll_rate_.update(out.setpoint.rate_rad_s.x, gyro_rad_s.x, dt_s);
  out.torque.pitch = pitch_rate_.update(out.setpoint.rate_rad_s.y, gyro_rad_s.y, dt_s);
  out.torque.yaw = yaw_rate_.update(out.setpoint.rate_rad_s.z, gyro_rad_s.z, dt_s);
  out.mix = mix_quad_x(sticks.throttle, out.torque);
  return out;
}

void AttitudeController::reset() {
  roll_rate_.reset();
  pitch_rate_.reset();
  yaw_rate_.reset();
}

}  // namespace cfn::ctl
