// Behaviour of the Simbody quadrotor: forces, signs, motor lag, ground contact, reset,
// determinism and integration error.
#include "host_sim/physics/quadrotor.hpp"

#include "manoeuvre.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace cfn::physics {
namespace {

constexpr double kDt = 1e-3;  // the physics library's default step (RungeKutta2)
constexpr double kAltitudeM = 20.0;
constexpr double kCommandDelta = 0.05;  // differential command for the sign tests
// Stated in docs/physics.md: 1 ms vs 0.1 ms over the 5 s manoeuvre (default method).
constexpr double kStatedStepErrorM = 3e-3;
// The same for the races' step, one RungeKutta3 step per 2 ms (docs/physics.md).
constexpr double kStatedRaceStepErrorM = 0.3e-3;

std::array<double, 4> all(double c) { return {c, c, c, c}; }

void run(Quadrotor& quad, const std::array<double, 4>& commands, double seconds) {
  const long steps = std::lround(seconds / kDt);
  for (long k = 0; k < steps; ++k) quad.step(commands, kDt);
}

QuadParams without_drag() {
  QuadParams p = QuadParams::racing_5inch();
  p.drag_linear = 0.0;
  p.drag_quadratic = 0.0;
  p.drag_angular = 0.0;
  return p;
}

Eigen::Vector3d body_axis_in_world(const Quadrotor& quad, const Eigen::Vector3d& axis) {
  return quad.state().attitude * axis;
}

// Hover command on every motor, plus `delta` on the motors flagged in `plus` and minus `delta`
// on the others (collective thrust unchanged).
std::array<double, 4> differential(const QuadParams& p, std::array<bool, 4> plus) {
  std::array<double, 4> cmd{};
  for (int i = 0; i < 4; ++i) cmd[i] = p.hover_command() + (plus[i] ? kCommandDelta : -kCommandDelta);
  return cmd;
}

TEST(QuadParams, RacingDefaultsHaveThrustToWeightOfAtLeastFour) {
  const QuadParams p = QuadParams::racing_5inch();
  EXPECT_GE(4.0 * p.max_thrust_n / p.weight_n(), 4.0);
  EXPECT_NO_THROW(p.validate());
}

TEST(Quadrotor, HoverCommandThrustEqualsWeightAndHoldsAltitude) {
  Quadrotor quad;
  const QuadParams& p = quad.params();
  quad.reset(Eigen::Vector3d(0, 0, kAltitudeM), 0.0, false);  // rotors stopped: let them settle
  run(quad, all(p.hover_command()), 0.5);
  double total_thrust = 0;
  for (double t : quad.rotor_thrust_n()) total_thrust += t;
  EXPECT_NEAR(total_thrust, p.weight_n(), 0.01 * p.weight_n());

  quad.reset(Eigen::Vector3d(0, 0, kAltitudeM), 0.0, true);
  run(quad, all(p.hover_command()), 1.0);
  const double vz_before = quad.state().velocity_world_m_s.z();
  run(quad, all(p.hover_command()), 1.0);
  const double vertical_accel = (quad.state().velocity_world_m_s.z() - vz_before) / 1.0;
  EXPECT_LT(std::abs(vertical_accel), 0.01 * p.gravity_m_s2);
  EXPECT_NEAR(quad.state().position_m.z(), kAltitudeM, 1e-3);
  EXPECT_NEAR(quad.imu().accel_m_s2.z(), p.gravity_m_s2, 0.01 * p.gravity_m_s2);
}

TEST(Quadrotor, FreeFallWithMotorsOffFollowsGravity) {
  Quadrotor quad(without_drag());
  constexpr double kZ0 = 100.0;
  constexpr double kFallS = 2.0;
  quad.reset(Eigen::Vector3d(3, -4, kZ0), 0.3, false);
  run(quad, all(0.0), kFallS);
  const double g = quad.params().gravity_m_s2;
  EXPECT_NEAR(quad.state().position_m.z(), kZ0 - 0.5 * g * kFallS * kFallS, 1e-6);
  EXPECT_NEAR(quad.state().velocity_world_m_s.z(), -g * kFallS, 1e-9);
  EXPECT_NEAR(quad.state().position_m.x(), 3.0, 1e-9);
  EXPECT_LT(quad.imu().accel_m_s2.norm(), 1e-9);  // a falling accelerometer reads zero
  EXPECT_FALSE(quad.crashed());
}

TEST(Quadrotor, DragLimitsTopSpeedAtFullTiltAndFullThrust) {
  Quadrotor quad;
  const QuadParams& p = quad.params();
  // Pitched nose-down so that full thrust exactly carries the weight: all the rest pushes +x.
  const double full_thrust = 4.0 * p.max_thrust_n;
  const double tilt = std::acos(p.weight_n() / full_thrust);
  RigidState start;
  start.position_m = Eigen::Vector3d(0, 0, 1000);
  start.attitude = Eigen::Quaterniond(Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()));
  quad.reset(start, false);
  run(quad, all(1.0), 29.0);
  const double speed_before = quad.state().velocity_world_m_s.x();
  run(quad, all(1.0), 1.0);
  const Eigen::Vector3d v = quad.state().velocity_world_m_s;

  const double push = std::sqrt(full_thrust * full_thrust - p.weight_n() * p.weight_n());
  // drag_quadratic v^2 + drag_linear v = push
  const double terminal = (-p.drag_linear + std::sqrt(p.drag_linear * p.drag_linear +
                                                      4 * p.drag_quadratic * push)) /
                          (2 * p.drag_quadratic);
  EXPECT_NEAR(v.x(), terminal, 0.01 * terminal);
  EXPECT_LT(std::abs(v.x() - speed_before), 0.01);  // no longer accelerating
  EXPECT_LT(std::abs(v.z()), 0.05);
  EXPECT_GE(v.x(), 25.0);
  EXPECT_LE(v.x(), 35.0);
}

TEST(Quadrotor, SpeedingUpMotors0And2YawsLeft) {
  Quadrotor quad;
  quad.reset(Eigen::Vector3d(0, 0, kAltitudeM), 0.0, true);
  run(quad, differential(quad.params(), {true, false, true, false}), 0.2);
  const Eigen::Vector3d w = quad.state().angular_velocity_body_rad_s;
  EXPECT_GT(w.z(), 0.5);
  EXPECT_LT(std::abs(w.x()), 1e-9);
  EXPECT_LT(std::abs(w.y()), 1e-9);
  EXPECT_GT(body_axis_in_world(quad, Eigen::Vector3d::UnitX()).y(), 0.0);  // nose swings north
}

TEST(Quadrotor, MoreThrustOnLeftMotors0And3RollsRight) {
  Quadrotor quad;
  quad.reset(Eigen::Vector3d(0, 0, kAltitudeM), 0.0, true);
  run(quad, differential(quad.params(), {true, false, false, true}), 0.1);
  const Eigen::Vector3d w = quad.state().angular_velocity_body_rad_s;
  EXPECT_GT(w.x(), 1.0);  // rotation about +x
  EXPECT_LT(std::abs(w.y()), 1e-9);
  EXPECT_GT(body_axis_in_world(quad, Eigen::Vector3d::UnitY()).z(), 0.0);  // left side up
}

TEST(Quadrotor, MoreThrustOnRearMotors2And3PitchesNoseDown) {
  Quadrotor quad;
  quad.reset(Eigen::Vector3d(0, 0, kAltitudeM), 0.0, true);
  run(quad, differential(quad.params(), {false, false, true, true}), 0.1);
  const Eigen::Vector3d w = quad.state().angular_velocity_body_rad_s;
  EXPECT_GT(w.y(), 1.0);  // rotation about +y
  EXPECT_LT(std::abs(w.x()), 1e-9);
  EXPECT_LT(body_axis_in_world(quad, Eigen::Vector3d::UnitX()).z(), 0.0);  // nose down
  run(quad, all(quad.params().hover_command()), 0.3);
  EXPECT_GT(quad.state().velocity_world_m_s.x(), 0.0);  // and it accelerates forward
}

TEST(Quadrotor, RotorSpeedReaches63PercentOfAStepAfterOneTimeConstant) {
  Quadrotor quad;
  const QuadParams& p = quad.params();
  quad.reset(Eigen::Vector3d(0, 0, 500), 0.0, false);
  const long steps = std::lround(p.motor_time_constant_s / kDt);
  ASSERT_NEAR(steps * kDt, p.motor_time_constant_s, 1e-12);
  for (long k = 0; k < steps; ++k) quad.step(all(1.0), kDt);
  for (double w : quad.rotor_speed_rad_s()) {
    EXPECT_NEAR(w / p.max_rotor_speed_rad_s, 1.0 - std::exp(-1.0), 1e-9);
  }
}

TEST(Quadrotor, SteadyThrustIsLinearInCommand) {
  Quadrotor quad;
  const QuadParams& p = quad.params();
  quad.reset(Eigen::Vector3d(0, 0, 500), 0.0, false);
  run(quad, {0.5, 0.25, 1.0, 0.0}, 20 * p.motor_time_constant_s);
  const std::array<double, 4> thrust = quad.rotor_thrust_n();
  EXPECT_NEAR(thrust[0], 0.5 * p.max_thrust_n, 1e-6);
  EXPECT_NEAR(thrust[1], 0.25 * p.max_thrust_n, 1e-6);
  EXPECT_NEAR(thrust[2], 1.0 * p.max_thrust_n, 1e-6);
  EXPECT_NEAR(thrust[3], 0.0, 1e-6);
}

TEST(Quadrotor, GroundImpactCrashesStopsMotorsAndHoldsTheWreck) {
  Quadrotor quad;
  const QuadParams& p = quad.params();
  quad.reset(Eigen::Vector3d(1, 2, 3), 0.0, true);
  run(quad, all(0.0), 2.0);  // falls about 3 m: hits at about 7.5 m/s
  ASSERT_TRUE(quad.crashed());
  EXPECT_TRUE(quad.on_ground());
  EXPECT_DOUBLE_EQ(quad.state().position_m.z(), p.body_radius_m);
  EXPECT_EQ(quad.state().velocity_world_m_s, Eigen::Vector3d::Zero());

  const Eigen::Vector3d wreck = quad.state().position_m;
  const double speed_before = quad.rotor_speed_rad_s()[0];
  run(quad, all(1.0), 0.1);  // commands are ignored after a crash
  EXPECT_EQ(quad.state().position_m, wreck);
  EXPECT_EQ(quad.state().velocity_world_m_s, Eigen::Vector3d::Zero());
  EXPECT_LE(quad.rotor_speed_rad_s()[0], speed_before);
  run(quad, all(1.0), 1.0);
  for (double w : quad.rotor_speed_rad_s()) EXPECT_LT(w, 1e-6 * p.max_rotor_speed_rad_s);
  EXPECT_NEAR(quad.imu().accel_m_s2.z(), p.gravity_m_s2, 1e-12);  // resting on the ground
}

TEST(Quadrotor, DeclaredCrashInTheAirFallsAndComesToRest) {
  Quadrotor quad;
  quad.reset(Eigen::Vector3d(0, 0, 5), 0.0, true);
  quad.crash();
  run(quad, all(quad.params().hover_command()), 0.2);
  EXPECT_LT(quad.state().velocity_world_m_s.z(), -1.0);  // hover commands no longer hold it
  run(quad, all(quad.params().hover_command()), 2.0);
  EXPECT_TRUE(quad.crashed());
  EXPECT_TRUE(quad.on_ground());
  EXPECT_EQ(quad.state().velocity_world_m_s, Eigen::Vector3d::Zero());
}

TEST(Quadrotor, RestingOnTheGroundIsNotACrashAndCanTakeOff) {
  Quadrotor quad;
  const QuadParams& p = quad.params();
  quad.reset(Eigen::Vector3d(0, 0, p.body_radius_m), 0.0, false);
  run(quad, all(0.9 * p.hover_command()), 0.5);  // less than the weight: stays down
  EXPECT_TRUE(quad.on_ground());
  EXPECT_FALSE(quad.crashed());
  EXPECT_DOUBLE_EQ(quad.state().position_m.z(), p.body_radius_m);
  run(quad, all(2.0 * p.hover_command()), 0.5);
  EXPECT_FALSE(quad.on_ground());
  EXPECT_FALSE(quad.crashed());
  EXPECT_GT(quad.state().position_m.z(), p.body_radius_m + 0.1);
}

TEST(Quadrotor, ResetPutsTheVehicleAtRestAtThePoseAndClearsACrash) {
  Quadrotor quad;
  const QuadParams& p = quad.params();
  testing::fly_manoeuvre(quad, 1.0, kDt, 1, [](long, const RigidState&) {});
  quad.crash();
  const double clock = quad.time_s();
  const Eigen::Vector3d pose(1.0, 2.0, 3.0);
  constexpr double kYaw = 0.7;
  quad.reset(pose, kYaw, true);
  EXPECT_FALSE(quad.crashed());
  EXPECT_FALSE(quad.on_ground());
  EXPECT_EQ(quad.time_s(), clock);  // the race clock keeps running
  EXPECT_EQ(quad.time_us(), 1000000u);  // 1000 steps of 1 ms
  EXPECT_EQ(quad.state().position_m, pose);
  const Eigen::Quaterniond expected(Eigen::AngleAxisd(kYaw, Eigen::Vector3d::UnitZ()));
  EXPECT_LT(quad.state().attitude.angularDistance(expected), 1e-12);
  EXPECT_EQ(quad.state().velocity_world_m_s, Eigen::Vector3d::Zero());
  EXPECT_EQ(quad.state().angular_velocity_body_rad_s, Eigen::Vector3d::Zero());
  for (double t : quad.rotor_thrust_n()) EXPECT_NEAR(t, p.weight_n() / 4, 1e-9);
  run(quad, all(p.hover_command()), 0.5);  // and it hovers there
  EXPECT_LT((quad.state().position_m - pose).norm(), 1e-3);
}

TEST(Quadrotor, IdenticalInputsGiveBitIdenticalStates) {
  Quadrotor first;
  Quadrotor second;
  std::vector<RigidState> trace;
  testing::fly_manoeuvre(first, 2.0, kDt, 1, [&](long, const RigidState& s) { trace.push_back(s); });
  long mismatches = 0;
  testing::fly_manoeuvre(second, 2.0, kDt, 1, [&](long k, const RigidState& s) {
    const RigidState& a = trace[static_cast<size_t>(k)];
    if (a.position_m != s.position_m || a.attitude.coeffs() != s.attitude.coeffs() ||
        a.velocity_world_m_s != s.velocity_world_m_s ||
        a.angular_velocity_body_rad_s != s.angular_velocity_body_rad_s) {
      ++mismatches;
    }
  });
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(trace.back().velocity_world_m_s.norm(), 1.0);  // the manoeuvre did move it
}

bool same_bits(const RigidState& a, const RigidState& b) {
  return a.position_m == b.position_m && a.attitude.coeffs() == b.attitude.coeffs() &&
         a.velocity_world_m_s == b.velocity_world_m_s &&
         a.angular_velocity_body_rad_s == b.angular_velocity_body_rad_s;
}

// The direct RungeKutta2 (the default) and RungeKutta3 steps against Simbody's own
// Integrator::stepTo: the same states to the bit, with one internal step per call and two, then
// through a dive, a crash, the wreck held on the ground, a reset and a take-off.
TEST(Quadrotor, DirectRungeKuttaStepsGiveSimbodyIntegratorsStatesBitForBit) {
  for (const IntegrationMethod method : {IntegrationMethod::RungeKutta2, IntegrationMethod::RungeKutta3}) {
    const char* name = method == IntegrationMethod::RungeKutta2 ? "RungeKutta2" : "RungeKutta3";
    // Internal steps of 1 ms (races), 5 ms (RungeKutta2: some steps' error estimate is so large
    // that Simbody leaves them unprojected, AbstractIntegratorRep::attemptDAEStep) and 8 ms
    // (some projections also fail, and the step is kept).
    for (const double internal_s : {kDt, 5 * kDt, 8 * kDt}) {
      for (const double period : {internal_s, 2 * internal_s}) {
        SimOptions options;
        options.method = method;
        options.max_internal_step_s = internal_s;
        SimOptions reference = options;
        reference.step_through_simbody_integrator = true;
        Quadrotor direct(QuadParams::racing_5inch(), options);
        Quadrotor simbody(QuadParams::racing_5inch(), reference);
        std::vector<RigidState> trace;
        testing::fly_manoeuvre(simbody, 3.0, period, 1, [&](long, const RigidState& s) { trace.push_back(s); });
        long mismatches = 0;
        testing::fly_manoeuvre(direct, 3.0, period, 1, [&](long k, const RigidState& s) {
          mismatches += same_bits(trace[static_cast<size_t>(k)], s) ? 0 : 1;
        });
        EXPECT_EQ(mismatches, 0) << name << ", internal steps " << internal_s << " s, commands held " << period << " s";
        EXPECT_GT(trace.back().velocity_world_m_s.norm(), 1.0);
      }
    }
    SimOptions options;
    options.method = method;
    SimOptions reference = options;
    reference.step_through_simbody_integrator = true;
    Quadrotor direct(QuadParams::racing_5inch(), options);
    Quadrotor simbody(QuadParams::racing_5inch(), reference);
    long mismatches = 0;
    long steps = 0;
    const auto both = [&](const std::array<double, 4>& cmd, double seconds) {
      for (long k = 0; k < std::lround(seconds / kDt); ++k, ++steps) {
        direct.step(cmd, kDt);
        simbody.step(cmd, kDt);
        mismatches += same_bits(direct.state(), simbody.state()) ? 0 : 1;
      }
    };
    const QuadParams& p = direct.params();
    for (Quadrotor* q : {&direct, &simbody}) q->reset(Eigen::Vector3d(0, 0, 3.0), 0.3, true);
    both(differential(p, {true, true, false, false}), 0.4);  // pitch over and dive
    both(all(0.0), 2.0);                                      // falls, crashes, the wreck rests
    EXPECT_TRUE(direct.crashed() && simbody.crashed()) << name;
    for (Quadrotor* q : {&direct, &simbody}) q->reset(Eigen::Vector3d(1, 2, p.body_radius_m), -0.7, false);
    both(all(0.9), 1.0);                                      // from the ground, take off
    EXPECT_GT(direct.state().position_m.z(), 1.0) << name;
    EXPECT_EQ(mismatches, 0) << name << ": of " << steps << " steps";
  }
}

// The largest position gap over the 5 s manoeuvre between one internal step per command period
// and ten, for the method and the period given.
double gap_to_ten_times_smaller_steps(IntegrationMethod method, double period_s) {
  SimOptions coarse, fine;
  coarse.method = fine.method = method;
  coarse.max_internal_step_s = period_s;
  fine.max_internal_step_s = period_s / 10;
  Quadrotor coarse_quad(QuadParams::racing_5inch(), coarse), fine_quad(QuadParams::racing_5inch(), fine);
  std::vector<Eigen::Vector3d> coarse_positions;
  testing::fly_manoeuvre(coarse_quad, 5.0, period_s, 1, [&](long, const RigidState& s) {
    coarse_positions.push_back(s.position_m);
  });
  double max_error = 0;
  testing::fly_manoeuvre(fine_quad, 5.0, period_s, 10, [&](long k, const RigidState& s) {
    max_error = std::max(max_error, (s.position_m - coarse_positions[static_cast<size_t>(k)]).norm());
  });
  return max_error;
}

TEST(Quadrotor, OneMillisecondStepsStayWithinTheStatedErrorOfTenTimesSmallerSteps) {
  ASSERT_EQ(SimOptions{}.method, IntegrationMethod::RungeKutta2);  // the library's default
  const double max_error = gap_to_ten_times_smaller_steps(SimOptions{}.method, kDt);
  EXPECT_LT(max_error, kStatedStepErrorM);
  EXPECT_GT(max_error, 0.0);  // the two runs really used different steps
}

// The races' step (cfn::eval::PhysicsStep::Rk3Every2ms, the default since 2026-12-25): one
// RungeKutta3 step per 2 ms command, against the same commands flown with ten RungeKutta3 steps
// each. docs/physics.md states the bound.
TEST(Quadrotor, TheRacesRungeKutta3StepStaysWithinItsStatedErrorOfTenTimesSmallerSteps) {
  const double max_error = gap_to_ten_times_smaller_steps(IntegrationMethod::RungeKutta3, 2e-3);
  RecordProperty("max_error_mm", std::to_string(max_error * 1e3));
  std::printf("max position error of the race step: %.4f mm\n", max_error * 1e3);
  EXPECT_LT(max_error, kStatedRaceStepErrorM);
  EXPECT_GT(max_error, 0.0);  // the two runs really used different steps
}

TEST(Quadrotor, ImuAccelerometerReadsAccelerationMinusGravityInTheBodyFrame) {
  Quadrotor quad;
  const QuadParams& p = quad.params();
  std::vector<RigidState> states;
  std::vector<ImuReading> readings;
  testing::fly_manoeuvre(quad, 2.0, kDt, 1, [&](long, const RigidState& s) {
    states.push_back(s);
    readings.push_back(quad.imu());
  });
  const Eigen::Vector3d gravity(0, 0, -p.gravity_m_s2);
  for (size_t k = 100; k + 1 < states.size(); k += 97) {
    // Central difference of the world velocity around sample k.
    const Eigen::Vector3d accel_world =
        (states[k + 1].velocity_world_m_s - states[k - 1].velocity_world_m_s) / (2 * kDt);
    const Eigen::Vector3d expected = states[k].attitude.conjugate() * (accel_world - gravity);
    EXPECT_LT((readings[k].accel_m_s2 - expected).norm(), 0.05) << "sample " << k;
    EXPECT_EQ(readings[k].gyro_rad_s, states[k].angular_velocity_body_rad_s);
  }
}

TEST(Quadrotor, RejectsCommandsOutsideZeroToOneAndBadSteps) {
  Quadrotor quad;
  quad.reset(Eigen::Vector3d(0, 0, kAltitudeM), 0.0, true);
  try {
    quad.step({0.5, 0.5, 1.5, 0.5}, kDt);
    FAIL() << "command 1.5 accepted";
  } catch (const PhysicsError& e) {
    EXPECT_NE(std::string(e.what()).find("motor_commands[2]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(quad.step({std::nan(""), 0, 0, 0}, kDt), PhysicsError);
  EXPECT_THROW(quad.step({-0.1, 0, 0, 0}, kDt), PhysicsError);
  EXPECT_THROW(quad.step(all(0.5), 0.0), PhysicsError);
  EXPECT_THROW(quad.step(all(0.5), std::numeric_limits<double>::infinity()), PhysicsError);
  EXPECT_DOUBLE_EQ(quad.time_s(), 0.0);  // nothing was stepped
}

TEST(QuadParams, InvalidFieldsAreNamedInTheError) {
  QuadParams p = QuadParams::racing_5inch();
  p.mass_kg = -1.0;
  try {
    Quadrotor quad(p);
    FAIL() << "negative mass accepted";
  } catch (const PhysicsError& e) {
    EXPECT_NE(std::string(e.what()).find("mass_kg"), std::string::npos) << e.what();
  }
  p = QuadParams::racing_5inch();
  p.inertia_kg_m2 = Eigen::Vector3d(1e-3, 1e-3, 5e-3);  // violates the triangle inequality
  EXPECT_THROW(p.validate(), PhysicsError);
  p = QuadParams::racing_5inch();
  p.max_thrust_n = 1.0;  // cannot lift 0.7 kg with four rotors
  EXPECT_THROW(p.validate(), PhysicsError);
  p = QuadParams::racing_5inch();
  p.motor_time_constant_s = 0.0;
  EXPECT_THROW(p.validate(), PhysicsError);
}

}  // namespace
}  // namespace cfn::physics
