#include "host_sim/physics/quadrotor.hpp"

// Debian's Simbody is built without NDEBUG, and the layout of its State internals depends on
// it: the inline State code compiled here must see the same layout as the library's, or the
// library's calls bind to a copy built for another layout (a crash in realizeTopology, seen).
#pragma push_macro("NDEBUG")
#undef NDEBUG
#include <Simbody.h>
#pragma pop_macro("NDEBUG")

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <utility>

namespace cfn::physics {
namespace {

using SimTK::Real;

constexpr int kRotors = 4;
// Spin seen from above, as the yaw reaction on the body: CW rotors (0, 2) push the body +z.
constexpr std::array<double, kRotors> kYawSign{+1.0, -1.0, +1.0, -1.0};
// Rotor axis positions in the body xy plane, in units of arm / sqrt(2) (quad-X, 45 deg arms):
// 0 front-left, 1 front-right, 2 rear-right, 3 rear-left.
constexpr std::array<double, kRotors> kRotorX{+1.0, +1.0, -1.0, -1.0};
constexpr std::array<double, kRotors> kRotorY{+1.0, -1.0, -1.0, +1.0};

// The longest internal step DirectStep takes (Quadrotor::Impl says why).
constexpr double kDirectStepMaxS = 10e-3;

[[noreturn]] void fail(const std::string& what) { throw PhysicsError("cfn::physics: " + what); }

void require(bool ok, const char* field, double value, const char* rule) {
  if (!ok) {
    std::ostringstream msg;
    msg << "QuadParams." << field << " must be " << rule << " (got " << value << ")";
    fail(msg.str());
  }
}

bool positive(double x) { return std::isfinite(x) && x > 0.0; }
bool non_negative(double x) { return std::isfinite(x) && x >= 0.0; }

// Rotor speeds over one step: each rotor relaxes from `start` towards `target` with the motor
// time constant. Evaluated in closed form at any time of the step, so the integrator sees the
// exact first-order lag however it subdivides the step (no rotor state to integrate).
struct RotorBank {
  std::array<double, kRotors> start_rad_s{};
  std::array<double, kRotors> target_rad_s{};
  double segment_start_s = 0.0;
  double time_constant_s = 0.03;

  std::array<double, kRotors> speeds_at(double t_s) const {
    const double decay = std::exp(-(t_s - segment_start_s) / time_constant_s);
    std::array<double, kRotors> out{};
    for (int i = 0; i < kRotors; ++i) {
      out[i] = target_rad_s[i] + (start_rad_s[i] - target_rad_s[i]) * decay;
    }
    return out;
  }
};

double thrust_of_speed(const QuadParams& p, double speed_rad_s) {
  const double ratio = speed_rad_s / p.max_rotor_speed_rad_s;
  return p.max_thrust_n * ratio * ratio;  // thrust proportional to speed squared
}

// Thrust force (body frame) and torque (body frame, about the centre of mass) of the rotors.
void rotor_wrench(const QuadParams& p, const std::array<double, kRotors>& speeds,
                  Eigen::Vector3d& force_body, Eigen::Vector3d& torque_body) {
  const double half_diag = p.arm_m / std::sqrt(2.0);
  force_body.setZero();
  torque_body.setZero();
  for (int i = 0; i < kRotors; ++i) {
    const double thrust = thrust_of_speed(p, speeds[i]);
    force_body.z() += thrust;
    // r x (0, 0, T) = (y T, -x T, 0)
    torque_body.x() += kRotorY[i] * half_diag * thrust;
    torque_body.y() -= kRotorX[i] * half_diag * thrust;
    torque_body.z() += kYawSign[i] * p.yaw_torque_per_thrust_m * thrust;
  }
}

Eigen::Vector3d drag_force_world(const QuadParams& p, const Eigen::Vector3d& v_world) {
  return -(p.drag_linear + p.drag_quadratic * v_world.norm()) * v_world;
}

Eigen::Vector3d to_eigen(const SimTK::Vec3& v) { return {v[0], v[1], v[2]}; }
SimTK::Vec3 to_simtk(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Gravity, rotor thrust and yaw torque, body drag: one Simbody element (a second one, Simbody's
// Force::Gravity, cost 1.5-3 % of a step in its own realization; docs/physics.md).
class RotorsAndDrag : public SimTK::Force::Custom::Implementation {
public:
  RotorsAndDrag(const QuadParams& params, const RotorBank& rotors,
                const SimTK::SimbodyMatterSubsystem& matter, SimTK::MobilizedBodyIndex body)
      : params_(params), rotors_(rotors), matter_(matter), body_(body) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector&) const override {
    const SimTK::MobilizedBody& mobod = matter_.getMobilizedBody(body_);
    // One cache look-up for the pose and one for both velocities (each look-up is a
    // dynamic_cast inside Simbody, the largest single cost of a step).
    const SimTK::Rotation& r_wb = mobod.getBodyTransform(s).R();
    Eigen::Vector3d force_body;
    Eigen::Vector3d torque_body;
    rotor_wrench(params_, rotors_.speeds_at(s.getTime()), force_body, torque_body);
    const SimTK::SpatialVec& velocity = mobod.getBodyVelocity(s);
    const SimTK::Vec3& w_world = velocity[0];
    const SimTK::Vec3& v_world = velocity[1];
    const SimTK::Vec3 force_world =
        r_wb * to_simtk(force_body) + to_simtk(drag_force_world(params_, to_eigen(v_world)));
    const SimTK::Vec3 torque_world = r_wb * to_simtk(torque_body) - params_.drag_angular * w_world;
    // Gravity first: the sums are then the ones Force::Gravity and this element made, bit for bit.
    body_forces[body_] += SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0, 0, -params_.mass_kg * params_.gravity_m_s2));
    // The body origin is the centre of mass, so no moment arm is added here.
    body_forces[body_] += SimTK::SpatialVec(torque_world, force_world);
  }

  Real calcPotentialEnergy(const SimTK::State&) const override { return 0.0; }

private:
  const QuadParams& params_;
  const RotorBank& rotors_;
  const SimTK::SimbodyMatterSubsystem& matter_;
  SimTK::MobilizedBodyIndex body_;
};

std::unique_ptr<SimTK::Integrator> make_integrator(IntegrationMethod method,
                                                   const SimTK::MultibodySystem& system) {
  switch (method) {
    case IntegrationMethod::RungeKuttaMerson:
      return std::make_unique<SimTK::RungeKuttaMersonIntegrator>(system);
    case IntegrationMethod::RungeKutta3:
      return std::make_unique<SimTK::RungeKutta3Integrator>(system);
    case IntegrationMethod::RungeKutta2:
      return std::make_unique<SimTK::RungeKutta2Integrator>(system);
    case IntegrationMethod::SemiExplicitEuler2:
      return std::make_unique<SimTK::SemiExplicitEuler2Integrator>(system);
    case IntegrationMethod::SemiExplicitEuler:
      return std::make_unique<SimTK::SemiExplicitEulerIntegrator>(system, 1e-3);
  }
  fail("unknown IntegrationMethod");
}

// One fixed step of Simbody's RungeKutta2Integrator (explicit trapezoid rule with an embedded
// Euler error estimate) or RungeKutta3Integrator (Butcher's 3(2) with an embedded midpoint
// estimate), taken directly on the integrator's advanced state. It makes the calls
// AbstractIntegratorRep::stepTo makes for a fixed step, in the same order and with the same
// arithmetic, so the state it leaves is the same to the bit (docs/physics.md: every flight
// `cmp`-equal). What it leaves out is only what a fixed step throws away: the step-size
// controller's second error norm, the event and statistics bookkeeping, and copies of the state.
// Simbody stays the engine: realizations, the quaternion projection and the error weights are its.
// Resizes only when the size differs: a resize to the same size still calls into SimTKcommon,
// and the step's vectors keep their sizes from step to step.
void size_to(SimTK::Vector& v, int n) {
  if (v.size() != n) v.resize(n);
}

class DirectStep {
public:
  explicit DirectStep(IntegrationMethod method) : third_order_(method == IntegrationMethod::RungeKutta3) {}

  // Advances `s` (realized through Velocity or further) to time t1.
  void take(const SimTK::System& system, SimTK::State& s, double t1, double accuracy,
            double constraint_tolerance) {
    system.realize(s, SimTK::Stage::Acceleration);  // the derivatives at the step's start
    const double t0 = s.getTime();
    const int ny = s.getNY(), nq = s.getNQ(), nu = s.getNU();
    y0_ = s.getY();
    f0_ = s.getYDot();
    relative_scaling(s.getU(), s.getUWeights(), u_scale_);  // frozen for the step, as Simbody does
    const double h = t1 - t0;
    size_to(y_, ny);
    // The arithmetic on raw element pointers: a Vector's operator[] is a call into SimTKcommon
    // per element (MatrixHelper::updElt), which cost more than the arithmetic.
    const double* y0 = y0_.getContiguousScalarData();
    const double* f0 = f0_.getContiguousScalarData();
    double* y = y_.updContiguousScalarData();
    if (third_order_) {
      // f1 = f(t0 + h/2, y0 + (h/2) f0), f2 = f(t1, y0 + h (2 f1 - f0)),
      // y1 = y0 + (h/6)(f0 + 4 f1 + f2); the embedded estimate is the midpoint y0 + h f1.
      for (int i = 0; i < ny; ++i) y[i] = y0[i] + (h / 2) * f0[i];
      set_and_realize(system, s, t0 + h / 2, SimTK::Stage::Acceleration);
      f1_ = s.getYDot();
      const double* f1 = f1_.getContiguousScalarData();
      for (int i = 0; i < ny; ++i) y[i] = y0[i] + h * (2 * f1[i] - f0[i]);
      set_and_realize(system, s, t1, SimTK::Stage::Acceleration);
      f2_ = s.getYDot();
      const double* f2 = f2_.getContiguousScalarData();
      for (int i = 0; i < ny; ++i) y[i] = y0[i] + (h / 6) * (f0[i] + 4 * f1[i] + f2[i]);
    } else {
      // f1 = f(t1, y0 + h f0), y1 = y0 + (h/2)(f0 + f1); the embedded estimate is Euler's
      // y0 + h f1.
      for (int i = 0; i < ny; ++i) y[i] = y0[i] + h * f0[i];
      set_and_realize(system, s, t1, SimTK::Stage::Acceleration);
      f1_ = s.getYDot();
      const double* f1 = f1_.getContiguousScalarData();
      for (int i = 0; i < ny; ++i) y[i] = y0[i] + (h / 2) * (f0[i] + f1[i]);
    }
    set_and_realize(system, s, t1, SimTK::Stage::Velocity);  // the value, through kinematics

    // Its error against the embedded estimate y0 + h f1 (of both methods).
    const double* y1 = s.getY().getContiguousScalarData();
    const double* f1 = f1_.getContiguousScalarData();
    size_to(err_, ny);
    double* err = err_.updContiguousScalarData();
    for (int i = 0; i < ny; ++i) err[i] = std::abs(y1[i] - (y0[i] + h * f1[i]));
    // Simbody does not project a step whose error is beyond 2^order times its accuracy.
    if (error_norm(system, s, nq, nu) > (third_order_ ? 8.0 : 4.0) * accuracy) return;

    SimTK::ProjectOptions options;
    options.setRequiredAccuracy(constraint_tolerance);
    options.setProjectionLimit(std::max(2 * constraint_tolerance, std::sqrt(constraint_tolerance)));
    options.setOption(SimTK::ProjectOptions::LocalOnly);
    options.setOption(SimTK::ProjectOptions::DontThrow);
    SimTK::ProjectResults results;
    SimTK::VectorView q_err = err_(0, nq);
    system.projectQ(s, q_err, options, results);  // the attitude quaternion back to unit norm
    // A projection that fails (an error beyond the projection limit: steps of 8 ms in the
    // manoeuvre, never the 1 ms of a race) ends the step where it is, and the step is kept:
    // Simbody's own behaviour for a fixed step, kept for the bits.
    if (results.getExitStatus() != SimTK::ProjectResults::Succeeded) return;
    system.prescribeU(s);
    system.realize(s, SimTK::Stage::Velocity);
    results.clear();
    SimTK::VectorView u_err = err_(nq, nu);
    system.projectU(s, u_err, options, results);  // no velocity constraints: changes nothing
  }

private:
  void set_and_realize(const SimTK::System& system, SimTK::State& s, double t,
                       SimTK::Stage last) const {
    s.updY() = y_;
    s.updTime() = t;
    system.realize(s, SimTK::Stage::Time);
    system.prescribeQ(s);
    system.realize(s, SimTK::Stage::Position);
    system.prescribeU(s);
    system.realize(s, last);
  }

  // Scale min(w, 1/|v|) per variable: relative where the value is large, absolute otherwise.
  static void relative_scaling(const SimTK::Vector& v, const SimTK::Vector& w, SimTK::Vector& out) {
    const int n = v.size();
    size_to(out, n);
    const double* vp = v.getContiguousScalarData();
    const double* wp = w.getContiguousScalarData();
    double* o = out.updContiguousScalarData();
    for (int i = 0; i < n; ++i) {
      const double vi = std::abs(vp[i]);
      o[i] = vi * wp[i] > 1 ? 1 / vi : wp[i];
    }
  }

  // Simbody's RMS error norm: the q part weighted as N Wu N+ dq, the u part by the scales.
  // (No z variables: the rotor lag is in closed form.)
  double error_norm(const SimTK::System& system, const SimTK::State& s, int nq, int nu) {
    size_to(du_, nu);
    system.multiplyByNPInv(s, err_(0, nq), du_);
    const double* wu = s.getUWeights().getContiguousScalarData();
    double* du = du_.updContiguousScalarData();
    for (int i = 0; i < nu; ++i) du[i] = du[i] * wu[i];
    size_to(dq_w_, nq);
    system.multiplyByN(s, du_, dq_w_);
    const double q_norm = dq_w_.normRMS();
    const double u_norm = err_(nq, nu).weightedNormRMS(u_scale_);
    return q_norm >= u_norm ? q_norm : u_norm;
  }

  bool third_order_;
  SimTK::Vector y0_, f0_, f1_, f2_, y_, err_, u_scale_, du_, dq_w_;
};

}  // namespace

QuadParams QuadParams::racing_5inch() { return QuadParams{}; }

double QuadParams::hover_command() const { return weight_n() / (kRotors * max_thrust_n); }

void QuadParams::validate() const {
  require(positive(mass_kg), "mass_kg", mass_kg, "> 0");
  require(positive(arm_m), "arm_m", arm_m, "> 0");
  for (int i = 0; i < 3; ++i) {
    require(positive(inertia_kg_m2[i]), "inertia_kg_m2", inertia_kg_m2[i], "> 0 on every axis");
  }
  const Eigen::Vector3d& j = inertia_kg_m2;
  const bool triangle = j.x() <= j.y() + j.z() && j.y() <= j.x() + j.z() && j.z() <= j.x() + j.y();
  require(triangle, "inertia_kg_m2", j.maxCoeff(),
          "a physical rigid body's inertia (each moment <= sum of the other two)");
  require(positive(max_thrust_n), "max_thrust_n", max_thrust_n, "> 0");
  require(positive(max_rotor_speed_rad_s), "max_rotor_speed_rad_s", max_rotor_speed_rad_s, "> 0");
  require(positive(motor_time_constant_s), "motor_time_constant_s", motor_time_constant_s, "> 0");
  require(non_negative(yaw_torque_per_thrust_m), "yaw_torque_per_thrust_m",
          yaw_torque_per_thrust_m, ">= 0");
  require(non_negative(drag_linear), "drag_linear", drag_linear, ">= 0");
  require(non_negative(drag_quadratic), "drag_quadratic", drag_quadratic, ">= 0");
  require(non_negative(drag_angular), "drag_angular", drag_angular, ">= 0");
  require(positive(body_radius_m), "body_radius_m", body_radius_m, "> 0");
  require(non_negative(crash_speed_m_s), "crash_speed_m_s", crash_speed_m_s, ">= 0");
  require(non_negative(gravity_m_s2), "gravity_m_s2", gravity_m_s2, ">= 0");
  require(4.0 * max_thrust_n > weight_n(), "max_thrust_n", max_thrust_n,
          "large enough that four rotors lift the weight");
}

struct Quadrotor::Impl {
  QuadParams params;
  SimOptions options;
  // Declared before the system: the force element keeps references to these two.
  RotorBank rotors;

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  SimTK::MobilizedBodyIndex body;
  SimTK::State default_state;
  std::unique_ptr<SimTK::Integrator> integrator;
  // RungeKutta2 (the default) and RungeKutta3 step through DirectStep; the integrator still
  // starts and restarts the state (initialize, reinitialize) and steps the other methods.
  std::optional<DirectStep> direct;
  double internal_step_s = -1.0;

  RigidState state;
  double time_s = 0.0;
  bool crashed = false;
  bool on_ground = false;

  Impl(const QuadParams& p, const SimOptions& o) : params(p), options(o) {
    params.validate();
    if (!positive(options.max_internal_step_s)) {
      std::ostringstream msg;
      msg << "SimOptions.max_internal_step_s must be > 0 (got " << options.max_internal_step_s
          << ")";
      fail(msg.str());
    }
    rotors.time_constant_s = params.motor_time_constant_s;

    const Eigen::Vector3d& j = params.inertia_kg_m2;
    const SimTK::Body::Rigid rigid(SimTK::MassProperties(
        params.mass_kg, SimTK::Vec3(0), SimTK::Inertia(j.x(), j.y(), j.z())));
    SimTK::MobilizedBody::Free free_body(matter.Ground(), SimTK::Transform(), rigid,
                                         SimTK::Transform());
    body = free_body.getMobilizedBodyIndex();
    // Simbody's Force::Custom takes ownership of the implementation it is handed.
    const SimTK::Force::Custom rotors_and_drag(forces,
                                               new RotorsAndDrag(params, rotors, matter, body));
    default_state = system.realizeTopology();

    integrator = make_integrator(options.method, system);
    // Internal steps up to 10 ms: measured to give Simbody's states to the bit (manoeuvre steps of
    // 1, 2, 5 and 8 ms in the tests, where steps go unprojected and projections fail). From 12 ms
    // on Simbody's RungeKutta2 integrator was seen to take more than one step per interval (the
    // states part from the first step), so longer steps of either method go through it.
    const bool direct_method = options.method == IntegrationMethod::RungeKutta2 ||
                               options.method == IntegrationMethod::RungeKutta3;
    if (direct_method && !options.step_through_simbody_integrator &&
        options.max_internal_step_s <= kDirectStepMaxS) {
      direct.emplace(options.method);
    }
    // Fixed steps: the step size is chosen for speed and accuracy (docs/physics.md), and the
    // error estimate must not make the cost depend on the manoeuvre.
    integrator->setAllowInterpolation(false);
    // The attitude quaternion is projected back to unit norm when its error exceeds this.
    integrator->setConstraintTolerance(1e-10);
  }

  const SimTK::MobilizedBody& mobod() const { return matter.getMobilizedBody(body); }

  void read_state(const SimTK::State& s) {
    const SimTK::Vector& q = s.getQ();  // Free mobilizer: quaternion (w, x, y, z), position
    const SimTK::Vector& u = s.getU();  // angular velocity, linear velocity, both in world
    state.attitude = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
    state.position_m = {q[4], q[5], q[6]};
    state.velocity_world_m_s = {u[3], u[4], u[5]};
    state.angular_velocity_body_rad_s =
        state.attitude.conjugate() * Eigen::Vector3d(u[0], u[1], u[2]);
  }

  // Starts the integrator from `pose` at rest or moving, at the current clock.
  void start_from(const RigidState& pose) {
    SimTK::State s = default_state;
    const Eigen::Quaterniond qa = pose.attitude.normalized();
    const SimTK::Rotation r_wb(SimTK::Quaternion(qa.w(), qa.x(), qa.y(), qa.z()));
    mobod().setQToFitTransform(s, SimTK::Transform(r_wb, to_simtk(pose.position_m)));
    const Eigen::Vector3d w_world = qa * pose.angular_velocity_body_rad_s;
    mobod().setUToFitVelocity(
        s, SimTK::SpatialVec(to_simtk(w_world), to_simtk(pose.velocity_world_m_s)));
    s.setTime(time_s);
    integrator->initialize(s);
    read_state(integrator->getState());
  }

  // The ground holds the body: centre at body radius, at rest, attitude kept.
  void hold_on_ground() {
    RigidState held = state;
    held.position_m.z() = params.body_radius_m;
    held.velocity_world_m_s.setZero();
    held.angular_velocity_body_rad_s.setZero();
    SimTK::State& s = integrator->updAdvancedState();
    const Eigen::Quaterniond& qa = held.attitude;
    const SimTK::Rotation r_wb(SimTK::Quaternion(qa.w(), qa.x(), qa.y(), qa.z()));
    mobod().setQToFitTransform(s, SimTK::Transform(r_wb, to_simtk(held.position_m)));
    mobod().setUToFitVelocity(s, SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0)));
    integrator->reinitialize(SimTK::Stage::Position, false);
    state = held;
    on_ground = true;
  }

  void set_rotor_segment(const std::array<double, kRotors>& targets_rad_s) {
    rotors.start_rad_s = rotors.speeds_at(time_s);
    rotors.target_rad_s = targets_rad_s;
    rotors.segment_start_s = time_s;
  }

  void step(const std::array<double, 4>& commands, double dt_s) {
    if (!positive(dt_s)) {
      std::ostringstream msg;
      msg << "Quadrotor::step dt_s must be > 0 and finite (got " << dt_s << ")";
      fail(msg.str());
    }
    std::array<double, kRotors> targets{};
    for (int i = 0; i < kRotors; ++i) {
      const double c = commands[i];
      if (!(c >= 0.0 && c <= 1.0)) {
        std::ostringstream msg;
        msg << "Quadrotor::step motor_commands[" << i << "] must be in [0, 1] (got " << c << ")";
        fail(msg.str());
      }
      // Command is linear in steady thrust: thrust = c * max_thrust, speed = sqrt(c) * max.
      targets[i] = crashed ? 0.0 : params.max_rotor_speed_rad_s * std::sqrt(c);
    }
    set_rotor_segment(targets);
    const double t_end = time_s + dt_s;

    if (crashed && on_ground) {  // wreck at rest: only the rotors keep spinning down
      time_s = t_end;
      return;
    }

    const double n_internal = std::ceil(dt_s / options.max_internal_step_s - 1e-9);
    const double h = dt_s / n_internal;
    if (h != internal_step_s) {
      integrator->setFixedStepSize(h);
      internal_step_s = h;
    }
    // No reinitialisation for the new rotor targets: rotor speed is continuous across the step
    // boundary (the segment starts where the last one ended), so the forces Simbody holds for
    // the step start are still exact, and later stages see the new targets through the time.
    // This halves the per-step cost (measured: docs/physics.md).
    if (direct) {
      SimTK::State& s = integrator->updAdvancedState();
      const double accuracy = integrator->getAccuracyInUse();
      const double tolerance = integrator->getConstraintToleranceInUse();
      for (int k = 0; k <= static_cast<int>(n_internal) && s.getTime() < t_end; ++k) {
        // Where Simbody's fixed step ends (AbstractIntegratorRep::takeOneStep): at t_end when
        // that is about one step away, else one step on.
        const double t0 = s.getTime();
        const double t1 = t_end < t0 + 0.95 * h || !(t_end > t0 + 1.001 * h) ? t_end : t0 + h;
        direct->take(system, s, t1, accuracy, tolerance);
      }
    } else {
      // After (re)initialisation Simbody first returns StartOfContinuousInterval without moving.
      for (int call = 0; call < 4 && integrator->getTime() < t_end; ++call) {
        integrator->stepTo(t_end);
      }
    }
    if (integrator->getTime() != t_end) {
      fail("Quadrotor::step: Simbody integrator did not reach the end of the step");
    }
    read_state(integrator->getState());
    time_s = integrator->getState().getTime();

    if (state.position_m.z() <= params.body_radius_m) {
      if (!crashed && state.velocity_world_m_s.norm() > params.crash_speed_m_s) {
        crash();
      }
      hold_on_ground();
    } else {
      on_ground = false;
    }
  }

  void crash() {
    crashed = true;
    set_rotor_segment({0.0, 0.0, 0.0, 0.0});
  }

  void reset(const RigidState& pose, bool rotors_at_hover) {
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(pose.position_m[i]) || !std::isfinite(pose.velocity_world_m_s[i]) ||
          !std::isfinite(pose.angular_velocity_body_rad_s[i])) {
        fail("Quadrotor::reset state must be finite (position, velocity, angular velocity)");
      }
    }
    if (!(pose.attitude.norm() > 0.0) || !std::isfinite(pose.attitude.norm())) {
      fail("Quadrotor::reset attitude must be a finite non-zero quaternion");
    }
    crashed = false;
    on_ground = false;
    const double hover_speed = params.max_rotor_speed_rad_s * std::sqrt(params.hover_command());
    const double speed = rotors_at_hover ? hover_speed : 0.0;
    rotors.start_rad_s.fill(speed);
    rotors.target_rad_s.fill(speed);
    rotors.segment_start_s = time_s;
    start_from(pose);
    if (state.position_m.z() <= params.body_radius_m) {
      hold_on_ground();
    }
  }

  ImuReading imu() const {
    ImuReading r;
    r.gyro_rad_s = state.angular_velocity_body_rad_s;
    if (on_ground) {
      // At rest the ground's push cancels gravity: the specific force is straight up.
      r.accel_m_s2 = state.attitude.conjugate() * Eigen::Vector3d(0, 0, params.gravity_m_s2);
      return r;
    }
    // Specific force = everything except gravity, divided by the mass.
    Eigen::Vector3d force_body;
    Eigen::Vector3d torque_body;
    rotor_wrench(params, rotors.speeds_at(time_s), force_body, torque_body);
    force_body += state.attitude.conjugate() * drag_force_world(params, state.velocity_world_m_s);
    r.accel_m_s2 = force_body / params.mass_kg;
    return r;
  }
};

Quadrotor::Quadrotor(const QuadParams& params, const SimOptions& options)
    : impl_(std::make_unique<Impl>(params, options)) {
  reset(Eigen::Vector3d(0, 0, params.body_radius_m), 0.0, false);
}

Quadrotor::~Quadrotor() = default;
Quadrotor::Quadrotor(Quadrotor&&) noexcept = default;
Quadrotor& Quadrotor::operator=(Quadrotor&&) noexcept = default;

void Quadrotor::reset(const Eigen::Vector3d& position_m, double yaw_rad, bool rotors_at_hover) {
  if (!std::isfinite(yaw_rad)) fail("Quadrotor::reset yaw_rad must be finite");
  RigidState pose;
  pose.position_m = position_m;
  pose.attitude = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  impl_->reset(pose, rotors_at_hover);
}

void Quadrotor::reset(const RigidState& state, bool rotors_at_hover) {
  impl_->reset(state, rotors_at_hover);
}

void Quadrotor::step(const std::array<double, 4>& motor_commands, double dt_s) {
  impl_->step(motor_commands, dt_s);
}

const RigidState& Quadrotor::state() const { return impl_->state; }
ImuReading Quadrotor::imu() const { return impl_->imu(); }

std::array<double, 4> Quadrotor::rotor_speed_rad_s() const {
  return impl_->rotors.speeds_at(impl_->time_s);
}

std::array<double, 4> Quadrotor::rotor_thrust_n() const {
  std::array<double, 4> out = rotor_speed_rad_s();
  for (double& t : out) t = thrust_of_speed(impl_->params, t);
  return out;
}

bool Quadrotor::on_ground() const { return impl_->on_ground; }
bool Quadrotor::crashed() const { return impl_->crashed; }
void Quadrotor::crash() { impl_->crash(); }
double Quadrotor::time_s() const { return impl_->time_s; }
std::uint64_t Quadrotor::time_us() const {
  return static_cast<std::uint64_t>(std::llround(impl_->time_s * 1e6));
}
const QuadParams& Quadrotor::params() const { return impl_->params; }

}  // namespace cfn::physics
