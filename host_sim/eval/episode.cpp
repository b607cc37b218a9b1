#include "host_sim/eval/episode.hpp"

#include "host_sim/eval/scene.hpp"
#include "host_sim/render/camera.hpp"
#include "host_sim/world/gate.hpp"
#include "host_sim/world/waypoints.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cfn::eval {
namespace {

uint64_t camera_frame_time_us(uint64_t k) { return k * 1000000ull / kCameraHz; }

proto::PilotKind pilot_kind(const std::string& name) {
  if (name == "pid1") return proto::PilotKind::Pid1;
  if (name == "pid2") return proto::PilotKind::Pid2;
  if (name == "cfn") return proto::PilotKind::Cfn;
  throw std::runtime_error("unknown pilot '" + name + "' (expected pid1, pid2 or cfn)");
}

// The move a -> b crosses the gate's plane forwards near the gate but outside its opening.
bool crosses_plane_outside_opening(const world::Gate& g, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                   double near_m) {
  const double da = (a - g.center).dot(g.normal), db = (b - g.center).dot(g.normal);
  if (!(da < 0.0 && db >= 0.0)) return false;
  const Eigen::Vector3d p = a + (b - a) * (da / (da - db));
  const Eigen::Vector3d off = p - g.center;
  if (off.norm() > near_m) return false;
  return std::abs(off.dot(g.right)) > 0.5 * g.width_m || std::abs(off.dot(g.up)) > 0.5 * g.height_m;
}

}  // namespace

const char* leave_reason_name(LeaveReason r) {
  switch (r) {
    case LeaveReason::None: return "none";
    case LeaveReason::Crashed: return "crashed";
    case LeaveReason::Ground: return "ground";
    case LeaveReason::Corridor: return "corridor";
    case LeaveReason::GatePlaneMiss: return "gate-plane-miss";
    case LeaveReason::GateTimeout: return "gate-timeout";
  }
  return "?";
}

physics::SimOptions sim_options_of(PhysicsStep physics) {
  physics::SimOptions sim;  // RungeKutta2, internal steps of 1 ms
  if (physics == PhysicsStep::Rk3Every2ms) {
    sim.method = physics::IntegrationMethod::RungeKutta3;
    sim.max_internal_step_s = kFirmwareStepUs * 1e-6;
  }
  return sim;
}

uint64_t physics_step_us_of(PhysicsStep physics) {
  return physics == PhysicsStep::Rk3Every2ms ? kFirmwareStepUs : kPhysicsStepUs;
}

Episode::Episode(bridge::FcLink& link) : link_(link) {}
Episode::~Episode() = default;

void Episode::reset(const world::Track& track, const RaceOptions& opt) {
  pilot_ = pilot_kind(opt.pilot);
  perception_ = opt.perception;
  waypoint_noise_.reset();
  if (opt.waypoint_noise.on()) {
    if (opt.perception) throw std::invalid_argument("waypoint noise is added to ground-truth waypoints, not with perception");
    waypoint_noise_.emplace(opt.waypoint_noise, 1.0 / kCameraHz, opt.seed);
  }
  truth_options_ = opt.truth_frames;
  if (truth_options_.waypoint < 0 || truth_options_.waypoint > static_cast<int>(world::kWaypointCount))
    throw std::invalid_argument("truth_frames.waypoint must be 1-5, or 0 for any (got " +
                                std::to_string(truth_options_.waypoint) + ")");
  if (truth_options_.on() && !opt.perception)
    throw std::invalid_argument("truth_frames chooses frames of a perception flight: it needs perception");
  if (!(truth_options_.share >= 0.0 && truth_options_.share <= 1.0))
    throw std::invalid_argument("truth_frames.share must be in [0, 1] (got " + std::to_string(truth_options_.share) + ")");
  if (truth_options_.when == TruthFrames::When::AfterReset && !(truth_options_.seconds > 0.0))
    throw std::invalid_argument("truth_frames.seconds must be > 0 (got " + std::to_string(truth_options_.seconds) + ")");
  host_perception_.reset();
  if (!opt.host_perception_model.empty()) {
    if (opt.perception || opt.waypoint_noise.on() || truth_options_.on())
      throw std::invalid_argument("host perception flies its own network's waypoints: not with perception, "
                                  "waypoint noise or truth frames");
    const learn::PerceptionArchitecture arch = learn::perception_architecture(opt.host_perception_arch);
    // The side inputs an episode can give: none, or the attitude (host_waypoints).
    if (arch.side_inputs != 0 && arch.side_inputs != learn::kAttitudeInputs)
      throw std::logic_error("Episode: host perception architecture '" + opt.host_perception_arch +
                             "' reads side inputs the episode does not know");
    host_perception_ =
        std::make_unique<learn::PerceptionNetwork>(learn::PerceptionNetwork::load(opt.host_perception_model, arch));
  }
  last_reset_us_.reset();
  truth_rng_.reset();
  if (truth_options_.when == TruthFrames::When::Random) truth_rng_.emplace(opt.seed * 0x9E3779B97F4A7C15ULL + 0x7275);
  truth_now_ = false;
  truth_frames_ = camera_frames_ = 0;
  referee_.reset();
  track_ = track;
  centerline_ = std::make_unique<world::Centerline>(track_.points());
  referee_ = std::make_unique<world::Referee>(track_, *centerline_);
  physics_step_us_ = physics_step_us_of(opt.physics);
  quad_ = std::make_unique<physics::Quadrotor>(physics::QuadParams::racing_5inch(), sim_options_of(opt.physics));
  quad_->reset(track_.path.front().pos, world::heading_yaw_rad(centerline_->tangent(0.0)));
  gate_reach_.clear();
  for (const auto& g : referee_->gates()) gate_reach_.push_back(world::gate_reach(g, quad_->params().body_radius_m));
  camera_.reset();
  if (opt.camera || opt.perception || host_perception_) {
    render::CameraParams params;
    params.network_input = opt.camera_input;
    params.uptilt_deg = opt.camera_uptilt_deg;
    params.supersample = opt.camera_supersample;
    camera_ = std::make_unique<render::Camera>(scene_of(track_, *centerline_, referee_->gates()), params,
                                               render::parse_condition(opt.condition), opt.seed);
  }
  t_us_ = 0;
  next_camera_k_ = 0;
  fc_step_ = 0;
  answer_ = bridge::FcResponse{};
  pending_waypoints_.reset();
  frame_.clear();
  pending_frame_ = false;
  last_ = StepEvents{};
  crashes_ = 0;
  speed_sum_ = max_speed_ = 0.0;
  on_track_steps_ = steps_ = 0;
}

bool Episode::on_track() const { return referee_->on_track(quad_->state().position_m, quad_->crashed()); }

Observation Episode::observation() const {
  Observation o;
  o.time_us = t_us_;
  o.state = &quad_->state();
  o.crashed = quad_->crashed();
  o.on_track = on_track();
  o.last = last_;
  o.finished = finished();
  return o;
}

void Episode::put_back_on_track() {
  const double length = centerline_->length();
  double s = std::fmod(referee_->progress_s(), length);
  if (s < 0) s += length;
  if (!referee_->finished()) {
    const double gate_s = referee_->gates()[static_cast<size_t>(referee_->next_gate())].s;
    double ahead = std::fmod(gate_s - s, length);  // how far the gate still is, along the track
    if (ahead < 0) ahead += length;
    if (ahead < kPutBackBeforeGate_m || ahead > length - kPutBackBeforeGate_m) s = gate_s - kPutBackBeforeGate_m;
  }
  quad_->reset(centerline_->position(s), world::heading_yaw_rad(centerline_->tangent(s)));
}

LeaveReason classify_leave(const world::Referee& referee, double corridor_half_width_m,
                           const Eigen::Vector3d& before, const Eigen::Vector3d& after, bool crashed,
                           int next_gate, const world::Referee::Event& ev) {
  using E = world::Referee::Event;
  if (ev.kind == E::GateMissed || (ev.kind == E::Finished && !ev.passed)) return LeaveReason::GateTimeout;
  if (crashed) return LeaveReason::Crashed;
  if (after.z() <= 0.0) return LeaveReason::Ground;
  if (!referee.on_track(after, false)) return LeaveReason::Corridor;
  const bool passed = ev.kind == E::GatePassed || (ev.kind == E::Finished && ev.passed);
  if (!passed && next_gate >= 0) {
    const world::Gate& g = referee.gates()[static_cast<size_t>(next_gate)];
    const double near_m = corridor_half_width_m + std::max(g.width_m, g.height_m);
    if (crosses_plane_outside_opening(g, before, after, near_m)) return LeaveReason::GatePlaneMiss;
  }
  return LeaveReason::None;
}

bool Episode::flies_on_truth(const std::array<Eigen::Vector3d, 5>& truth) {
  switch (truth_options_.when) {
    case TruthFrames::When::Never: return false;
    case TruthFrames::When::Random: return truth_rng_->uniform() < truth_options_.share;
    case TruthFrames::When::AfterReset:
      return last_reset_us_ && static_cast<double>(t_us_ - *last_reset_us_) < truth_options_.seconds * 1e6;
    case TruthFrames::When::OutOfView: break;
  }
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (truth_options_.waypoint != 0 && i + 1 != static_cast<std::size_t>(truth_options_.waypoint)) continue;
    if (!render::in_image(camera_->params(), render::project_body_point(camera_->params(), truth[i]))) return true;
  }
  return false;
}

std::array<Eigen::Vector3d, 5> Episode::host_waypoints(const std::vector<uint8_t>& frame,
                                                       const Eigen::Quaterniond& attitude) {
  // The trainer's input for a uint8 frame (learn::InputEncoding::Unit8), then the side inputs
  // the architecture reads (checked at reset): the attitude's bytes, as `cfn dataset
  // --attitude-input` records them.
  const auto n = static_cast<Eigen::Index>(frame.size());
  const int side = host_perception_->architecture().side_inputs;
  learn::Model::Matrix x(1, n + side);
  for (Eigen::Index j = 0; j < n; ++j) x(0, j) = learn::unit8_value(frame[static_cast<std::size_t>(j)]);
  if (side > 0) {
    const std::array<uint8_t, learn::kAttitudeInputs> att = learn::attitude_bytes(attitude);
    for (int k = 0; k < side; ++k) x(0, n + k) = learn::unit8_value(att[static_cast<std::size_t>(k)]);
  }
  const learn::Model::Matrix y = host_perception_->forward(x, false);
  std::array<Eigen::Vector3d, 5> w;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(3 * i);
    w[i] = Eigen::Vector3d(y(0, k), y(0, k + 1), y(0, k + 2));
  }
  return w;
}

const StepEvents& Episode::step() {
  last_ = StepEvents{};
  const physics::RigidState& s = quad_->state();

  // Camera rate: ground-truth waypoints (and the frame, when the camera runs).
  if (t_us_ >= camera_frame_time_us(next_camera_k_)) {
    ++next_camera_k_;
    pending_waypoints_ =
        world::ground_truth_waypoints(*centerline_, referee_->progress_s(), s.position_m, s.attitude);
    truth_now_ = flies_on_truth(*pending_waypoints_);
    ++camera_frames_;
    truth_frames_ += truth_now_ ? 1 : 0;
    if (waypoint_noise_) waypoint_noise_->apply(*pending_waypoints_);
    camera_tick_ = CameraTick{t_us_, s.position_m, s.attitude, s.velocity_world_m_s, referee_->progress_s()};
    if (camera_) {
      const cv::Mat gray = camera_->render_gray(s.position_m, s.attitude, t_us_ * 1e-6);
      frame_.assign(gray.datastart, gray.dataend);
      pending_frame_ = true;
      if (host_perception_) pending_waypoints_ = host_waypoints(frame_, s.attitude);
    }
  }

  // Firmware rate: one lockstep exchange.
  if (t_us_ % kFirmwareStepUs == 0) {
    const physics::ImuReading imu = quad_->imu();
    bridge::FcRequest req;
    req.time_us = t_us_;
    req.step = fc_step_++;
    req.gyro_body_rad_s = imu.gyro_rad_s;
    req.accel_body_m_s2 = imu.accel_m_s2;
    req.attitude = s.attitude;
    req.velocity_body_m_s = s.attitude.conjugate() * s.velocity_world_m_s;
    req.waypoints_body = pending_waypoints_;
    req.camera_frame = pending_frame_ ? &frame_ : nullptr;
    req.pilot = pilot_;
    req.waypoint_source =
        perception_ && !truth_now_ ? proto::WaypointSource::Perception : proto::WaypointSource::GroundTruth;
    req.arm = true;
    answer_ = link_.step(req);
    for (EpisodeObserver* o : observers_) o->on_exchange(*this, req, answer_);
    pending_waypoints_.reset();
    pending_frame_ = false;
  }

  const int next_gate = referee_->finished() ? -1 : referee_->next_gate();
  const Eigen::Vector3d before = quad_->state().position_m;
  const bool was_crashed = quad_->crashed();
  quad_->step(answer_.motors, physics_step_us_ * 1e-6);
  const Eigen::Vector3d after = quad_->state().position_m;
  if (!quad_->crashed()) {
    const auto& gates = referee_->gates();
    for (std::size_t i = 0; i < gates.size(); ++i) {
      if (!gate_reach_[i].may_meet(before, after)) continue;  // far away: cannot hit it
      if (world::segment_hits_gate_frame(gates[i], before, after, quad_->params().body_radius_m)) {
        quad_->crash();
        break;
      }
    }
  }
  if (quad_->crashed() && !was_crashed) {
    ++crashes_;
    last_.crashed_now = true;
    last_.crash_position = after;
  }

  const double t_s = (t_us_ + physics_step_us_) * 1e-6;
  last_.referee = referee_->step(t_s, before, after, quad_->crashed());  // no pass for a crashed vehicle
  last_.left_track = classify_leave(*referee_, track_.corridor_half_width_m, before, after, quad_->crashed(),
                                    next_gate, last_.referee);
  if (last_.referee.kind == world::Referee::Event::GateMissed) {
    quad_->reset(last_.referee.reset_position, last_.referee.reset_yaw_rad);
    last_reset_us_ = t_us_ + physics_step_us_;  // the time the vehicle is at rest at the gate
  }

  const double speed = quad_->state().velocity_world_m_s.norm();
  speed_sum_ += speed;
  max_speed_ = std::max(max_speed_, speed);
  on_track_steps_ += on_track() ? 1 : 0;
  ++steps_;
  t_us_ += physics_step_us_;
  for (EpisodeObserver* o : observers_) o->on_step(*this, last_);
  return last_;
}

}  // namespace cfn::eval
