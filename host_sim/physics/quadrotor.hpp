// The racing quadrotor as a Simbody rigid body: four lagged rotors, body drag, gravity and
// ground contact. Host code (double, heap); Simbody stays inside quadrotor.cpp.
//
// Frames and signs follow docs/architecture.md: world ENU (z up), body FLU, `attitude` rotates
// body -> world. Motors (quad-X, seen from above): 0 front-left CW, 1 front-right CCW,
// 2 rear-right CW, 3 rear-left CCW. A CW rotor pushes the body CCW (+z torque).
//
// Units: SI throughout (m, s, kg, N, rad). Motor commands are dimensionless in [0, 1].
// Parameter defaults and their reasoning: docs/physics.md.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

namespace cfn::physics {

// Bad parameters or inputs; the message names the field and the offending value.
class PhysicsError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

struct QuadParams {
  double mass_kg = 0.70;                   // all-up mass with battery
  double arm_m = 0.11;                     // centre to rotor axis (quad-X, 45 deg arms)
  Eigen::Vector3d inertia_kg_m2{1.7e-3, 2.4e-3, 3.9e-3};  // principal, about body x, y, z
  double max_thrust_n = 7.5;               // per rotor, at command 1
  double max_rotor_speed_rad_s = 2600.0;   // per rotor, at command 1
  double motor_time_constant_s = 0.03;     // first-order lag of rotor speed
  double yaw_torque_per_thrust_m = 0.016;  // rotor drag torque / thrust (N m per N)
  double drag_linear = 0.10;               // N per (m/s), opposes world velocity
  double drag_quadratic = 0.029;           // N per (m/s)^2, opposes world velocity
  double drag_angular = 5.0e-4;            // N m per (rad/s), opposes angular velocity
  double body_radius_m = 0.05;             // ground contact when centre height <= this
  double crash_speed_m_s = 0.5;            // ground contact faster than this is a crash
  double gravity_m_s2 = 9.81;

  // The defaults above: a 5-inch racing quad, thrust-to-weight 4.4.
  static QuadParams racing_5inch();
  // Command (same on all four motors) whose steady thrust equals the weight.
  double hover_command() const;
  double weight_n() const { return mass_kg * gravity_m_s2; }
  // Throws PhysicsError naming the first field that is out of range.
  void validate() const;
};

// The integration method Simbody uses inside each step (fixed step size).
enum class IntegrationMethod {
  RungeKuttaMerson,    // 4th order, 5 force evaluations per internal step
  RungeKutta3,         // 3rd order, 3 evaluations
  RungeKutta2,         // 2nd order, 2 evaluations
  SemiExplicitEuler2,  // 2nd order (extrapolated), 3 evaluations
  SemiExplicitEuler,   // 1st order, symplectic, 1 evaluation
};

struct SimOptions {
  IntegrationMethod method = IntegrationMethod::RungeKutta2;  // speed vs error: docs/physics.md
  // Largest internal step; a step(dt) longer than this is split into equal internal steps.
  double max_internal_step_s = 1.0e-3;
  // RungeKutta2 and RungeKutta3 are stepped directly on Simbody's state, with the calls and
  // arithmetic of Simbody's own fixed step (1.2x faster, the same states to the bit:
  // docs/physics.md). Set this to step them through Simbody's Integrator::stepTo instead: the
  // reference the tests hold the direct step to.
  bool step_through_simbody_integrator = false;
};

struct RigidState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();      // centre of mass, world
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // body -> world, unit
  Eigen::Vector3d velocity_world_m_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity_body_rad_s = Eigen::Vector3d::Zero();
};

// Ideal (noise-free) strapdown IMU at the centre of mass.
struct ImuReading {
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();   // body angular velocity, body frame
  Eigen::Vector3d accel_m_s2 = Eigen::Vector3d::Zero();   // specific force (a - g), body frame
};

class Quadrotor {
public:
  // Starts at rest on the ground at the world origin, rotors stopped, time 0.
  explicit Quadrotor(const QuadParams& params = QuadParams::racing_5inch(),
                     const SimOptions& options = SimOptions{});
  ~Quadrotor();
  Quadrotor(Quadrotor&&) noexcept;
  Quadrotor& operator=(Quadrotor&&) noexcept;
  Quadrotor(const Quadrotor&) = delete;
  Quadrotor& operator=(const Quadrotor&) = delete;

  // At rest at `position_m`, level, heading `yaw_rad` (0 faces +x, positive turns left);
  // rotors at hover speed (hover_command) or stopped. Clears a crash. The clock keeps running
  // (the referee resets mid-race). A centre at or below body_radius_m is put on the ground.
  void reset(const Eigen::Vector3d& position_m, double yaw_rad, bool rotors_at_hover = true);
  // Any pose and velocity (attitude is normalised). Same rotor and crash handling as above.
  void reset(const RigidState& state, bool rotors_at_hover = true);

  // Advances the simulated time by dt_s with the commands held (zero-order hold). Commands
  // must lie in [0, 1]; after a crash they are ignored and the rotors spin down.
  void step(const std::array<double, 4>& motor_commands, double dt_s);

  const RigidState& state() const;
  ImuReading imu() const;
  std::array<double, 4> rotor_speed_rad_s() const;
  std::array<double, 4> rotor_thrust_n() const;
  // True while the body is held on the ground (landed gently, or crashed and come to rest).
  bool on_ground() const;
  bool crashed() const;
  // Declares a crash (e.g. a gate-frame hit found by the world geometry): the motors stop, the
  // body falls and comes to rest on the ground until reset().
  void crash();
  double time_s() const;
  // The same clock in whole microseconds (the shared time convention), rounded to nearest.
  std::uint64_t time_us() const;
  const QuadParams& params() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cfn::physics
