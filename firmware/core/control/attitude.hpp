// Angle-mode attitude control: TAER sticks -> angle loop -> rate loop -> quad-X mixer.
//
//   roll set-point  = A * max_angle_rad        pitch set-point = E * max_angle_rad
//   yaw-rate set-point = R * max_yaw_rate_rad_s
//   angle loop (P on the Euler-angle error, from the state estimate):
//       rate set-point = angle_kp * (angle set-point - angle), clamped to +-max_tilt_rate_rad_s
//   rate loop (one Pid per body axis, on the gyro): rate set-point -> normalised torque demand
//   mixer: mix_quad_x(T, torque) (see mixer.hpp for the saturation policy).
// Signs: A > 0 -> positive roll (right) -> more thrust on the left motors 0 and 3; E > 0 ->
// nose down -> more thrust on the rear motors 2 and 3; R > 0 -> yaw left -> motors 0 and 2.
#pragma once

#include "firmware/core/control/mixer.hpp"
#include "firmware/core/control/pid.hpp"
#include "firmware/core/control/sticks.hpp"
#include "firmware/core/math/quat.hpp"
#include "firmware/core/math/vec3.hpp"

namespace cfn::ctl {

struct AttitudeConfig {
  fx::Q16 max_angle_rad;        // |roll|, |pitch| set-point at full stick
  fx::Q16 max_yaw_rate_rad_s;   // yaw-rate set-point at full rudder
  fx::Q16 angle_kp;             // (rad/s) per rad of angle error
  fx::Q16 max_tilt_rate_rad_s;  // bound of the roll/pitch rate set-points
  PidGains roll_rate;           // rad/s -> normalised torque
  PidGains pitch_rate;
  PidGains yaw_rate;
};

// A conservative default for a 5-inch racing quad at 500 Hz (the lead tunes it in the simulator).
AttitudeConfig default_attitude_config();

struct AttitudeSetpoint {
  fx::Q16 roll_rad;
  fx::Q16 pitch_rad;
  math::Vec3 rate_rad_s;  // body rate set-points after the angle loop
};

struct AttitudeOutput {
  MixerResult mix;
  TorqueDemand torque;
  AttitudeSetpoint setpoint;
};

class AttitudeController {
 public:
  explicit AttitudeController(const AttitudeConfig& config);

  // sticks are clamped to their ranges first; attitude is body -> world; gyro is body FLU.
  AttitudeOutput update(const Sticks& sticks, const math::Quat& attitude, const math::Vec3& gyro_rad_s,
                        fx::Q16 dt_s);
  void reset();

 private:
  AttitudeConfig config_;
  Pid roll_rate_;
  Pid pitch_rate_;
  Pid yaw_rate_;
};

}  // namespace cfn::ctl
