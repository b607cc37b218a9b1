// One 500 Hz step of the flight controller: (sensors, estimate, waypoints or sticks, mode, time)
// -> (motor commands, telemetry). Pure: no I/O, no clock, no heap; all state is in the object.
//
// Time: Input::time_us is a free-running uint32_t microsecond counter; every difference is taken
// modulo 2^32, so a wrap (every 71.6 minutes) is harmless. The step length is the difference to
// the previous step; the first step, and gaps longer than Config::max_step_us, use
// Config::nominal_step_us. A repeated time stamp (difference 0) integrates nothing.
//
// Freshness: a *_fresh flag says the matching field holds a new sample this step; the
// controller keeps the last sample and its time. Its age is now - time of the last sample
// (UINT32_MAX before the first one).
//
// Modes (Input::mode, honoured only while Input::arm is true):
//   Disarmed  motors 0, controllers reset.
//   Manual    Input::manual sticks -> angle mode.
//   Pid1/Pid2 the racing pilots on the last waypoints and estimate.
//   Cfn       the linked network pilot; while none is linked (or it answers Unavailable) the
//             controller flies PID1 instead, sets kFlagCfnUnavailable and counts the fallback.
// In a pilot mode, waypoints older than waypoint_stale_limit_us are not flown: the sticks
// become level hover (T = PID1 hover throttle) and kFlagWaypointsStale is set.
//
// Attitude and body rates the controllers fly on: the state estimate's attitude when it is fresh,
// else the last one propagated with the gyro (dead reckoning, q <- q (x) [1, w dt/2]); the gyro's
// rates when the IMU is fresh, else the rates between the last two estimates. So losing one of
// the two sources never freezes the loop that needs it.
//
// Failsafe (armed, any mode but Disarmed): if the IMU sample or the state estimate is older than
// stale_limit_us (default 100 ms), sticks become level attitude (A = E = R = 0) at
// failsafe_collective(config) = hover_throttle * failsafe_descent_ratio (below hover: a descent)
// and kFlagFailsafe is set. With both sources stale no attitude control is possible: the rate
// loops are reset and the four motors get the descent collective alone (no torque).
// Fresh inputs again before failsafe_disarm_after_us (default 12 s, a descent from about 25 m)
// -> normal flight resumes (recovery). Otherwise the controller disarms (motors 0) and latches
// kFlagFailsafeDisarmed until the arm switch is released (Input::arm == false).
#pragma once

#include <array>
#include <cstdint>

#include "firmware/core/control/attitude.hpp"
#include "firmware/core/control/mixer.hpp"
#include "firmware/core/control/sticks.hpp"
#include "firmware/core/math/quat.hpp"
#include "firmware/core/math/vec3.hpp"
#include "firmware/core/pilot/pilot_table.hpp"
#include "firmware/core/pilot/racing_pilot.hpp"

namespace cfn::fc {

enum class Mode : std::uint8_t { Disarmed, Manual, Pid1, Pid2, Cfn };

using Sticks = ctl::Sticks;

struct ImuSample {
  math::Vec3 gyro_rad_s;   // body FLU
  math::Vec3 accel_m_s2;   // body FLU specific force
};

struct StateEstimate {
  math::Quat attitude;          // body -> world
  math::Vec3 velocity_body_m_s;  // body FLU
};

struct Waypoints {
  std::array<math::Vec3, pilot::kWaypointCount> body_m;  // body FLU, nearest first
};

struct Input {
  std::uint32_t time_us = 0;
  Mode mode = Mode::Disarmed;
  bool arm = false;
  bool imu_fresh = false;
  ImuSample imu;
  bool estimate_fresh = false;
  StateEstimate estimate;
  bool waypoints_fresh = false;
  Waypoints waypoints;
  Sticks manual;
};

// Telemetry::failsafe_flags bits.
inline constexpr std::uint16_t kFlagImuStale = 1U << 0;
inline constexpr std::uint16_t kFlagEstimateStale = 1U << 1;
inline constexpr std::uint16_t kFlagWaypointsStale = 1U << 2;
inline constexpr std::uint16_t kFlagFailsafe = 1U << 3;          // failsafe descent active
inline constexpr std::uint16_t kFlagFailsafeDisarmed = 1U << 4;  // latched until arm released
inline constexpr std::uint16_t kFlagCfnUnavailable = 1U << 5;    // Cfn requested, PID1 flown
inline constexpr std::uint16_t kFlagMixerSaturated = 1U << 6;    // torques scaled by the mixer

inline constexpr std::uint32_t kNeverUs = 0xFFFFFFFFU;

struct Telemetry {
  Mode mode_requested = Mode::Disarmed;
  Mode mode_active = Mode::Disarmed;  // what actually flew (Disarmed when motors are off)
  bool armed = false;
  Sticks sticks;                      // the sticks given to the attitude controller
  std::uint16_t failsafe_flags = 0;
  std::uint32_t imu_age_us = kNeverUs;
  std::uint32_t estimate_age_us = kNeverUs;
  std::uint32_t waypoints_age_us = kNeverUs;
  std::uint32_t step_us = 0;          // step length used for this step
  ctl::TorqueDemand torque;
  fx::Q16 collective_applied;         // after the mixer's collective shift
  std::uint32_t step_count = 0;
  std::uint32_t failsafe_count = 0;       // entries into failsafe
  std::uint32_t failsafe_disarm_count = 0;
  std::uint32_t cfn_fallback_count = 0;   // steps flown on PID1 in place of the CFN
};

struct Output {
  ctl::MotorCommands motors{};
  Telemetry telemetry;
};

struct Config {
  ctl::AttitudeConfig attitude = ctl::default_attitude_config();
  pilot::PilotBank pilots;
  std::uint32_t nominal_step_us = 2000;            // 500 Hz
  std::uint32_t max_step_us = 20000;               // longer gaps count as one nominal step
  std::uint32_t stale_limit_us = 100000;           // IMU / estimate age that triggers failsafe
  std::uint32_t waypoint_stale_limit_us = 200000;  // waypoint age that stops the pilots
  // Failsafe collective / the configured hover throttle (pilots.pid1.hover_throttle); < 1:
  // the vehicle weighs more than the thrust and descends (drag bounds the rate).
  fx::Q16 failsafe_descent_ratio = fx::Q16::from_milli(920);
  std::uint32_t failsafe_disarm_after_us = 12000000;  // failsafe time before disarming
};

// The failsafe descent collective: hover throttle * failsafe_descent_ratio, within [0, 1].
fx::Q16 failsafe_collective(const Config& config);

class FlightController {
 public:
  explicit FlightController(const Config& config);

  Output step(const Input& input);

 private:
  struct Freshness {
    bool seen = false;
    std::uint32_t last_us = 0;
    std::uint32_t age(std::uint32_t now) const { return seen ? now - last_us : kNeverUs; }
  };

  Output disarmed_output(Telemetry telemetry);
  Sticks pilot_sticks(Mode mode, Telemetry& telemetry);

  Config config_;
  ctl::AttitudeController attitude_;
  bool has_last_step_ = false;
  std::uint32_t last_step_us_ = 0;
  Freshness imu_age_;
  Freshness estimate_age_;
  Freshness waypoints_age_;
  void update_attitude(const Input& input, std::uint32_t estimate_gap_us, std::uint32_t step_us);

  ImuSample imu_{};
  StateEstimate estimate_{};
  math::Quat attitude_estimate_{};  // flown attitude: estimate, or dead-reckoned from the gyro
  math::Vec3 estimate_rate_{};  // body rates between the last two estimates
  Waypoints waypoints_{};
  bool in_failsafe_ = false;
  std::uint32_t failsafe_since_us_ = 0;
  bool failsafe_disarm_latched_ = false;
  std::uint32_t step_count_ = 0;
  std::uint32_t failsafe_count_ = 0;
  std::uint32_t failsafe_disarm_count_ = 0;
  std::uint32_t cfn_fallback_count_ = 0;
};

}  // namespace cfn::fc
