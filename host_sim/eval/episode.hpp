// One flight as a steppable object: the loop that race, eval, dataset recording and the online
// CFN learner all drive (docs/architecture.md, "One episode, many drivers").
//
//  reset(track, options): the vehicle at rest at path[0] heading along the track, the referee
//                         and the camera fresh, simulated time 0.
//  step():                one physics step (2 ms, the default rk3-2ms; 1 ms with rk2-1ms).
//                         Before it, when due: the camera tick (60 Hz, at the first step at or
//                         after the frame's time:
//                         ground-truth waypoints, the frame when the camera runs) and one
//                         lockstep firmware exchange (500 Hz, through the FcLink). After it: the
//                         gate-frame collision check, the referee, a reset at a missed gate.
//  observation():         state, on-track feedback and the events of the last step.
//
// Observers see every exchange (request + answer) and every physics step; the flight log, the
// trajectory plot, the dataset recorder (RaceOptions::on_camera_frame) and the learner are
// observers, not branches of the loop. They are called in the order they were added.
//
// "Leaving the track" is known at once, at the physics step it happens (Observation::left_track):
// crashed (gate frame or ground impact), on the ground (z <= 0), outside the corridor, crossing
// the next gate's plane outside its opening (near the gate: within the corridor half width plus
// the gate's larger side of its centre), or the referee's 10 s gate timeout.
#pragma once

#include "host_sim/bridge/fc_link.hpp"
#include "host_sim/eval/race.hpp"
#include "host_sim/learn/model.hpp"
#include "host_sim/learn/dataset.hpp"
#include "host_sim/learn/model_file.hpp"
#include "host_sim/learn/perception_network.hpp"
#include "host_sim/physics/quadrotor.hpp"
#include "host_sim/world/centerline.hpp"
#include "host_sim/world/referee.hpp"
#include "host_sim/world/track.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace cfn::render {
class Camera;
}

namespace cfn::eval {

inline constexpr uint64_t kPhysicsStepUs = 1000;   // rk2-1ms's step; the default rk3-2ms steps kFirmwareStepUs
inline constexpr uint64_t kFirmwareStepUs = 2000;  // 500 Hz
inline constexpr uint64_t kCameraHz = 60;

// The quadrotor's integration options and the physics step (us) of a race's PhysicsStep.
physics::SimOptions sim_options_of(PhysicsStep physics);
uint64_t physics_step_us_of(PhysicsStep physics);

enum class LeaveReason : uint8_t { None, Crashed, Ground, Corridor, GatePlaneMiss, GateTimeout };
const char* leave_reason_name(LeaveReason r);

// How the move before -> after of one physics step left the track, if it did (the rules in the
// header comment, in this order of precedence: gate timeout, crashed, ground, corridor, gate
// plane). next_gate: the gate the referee expected before the step (-1 once finished);
// event: the referee's event of the step; crashed: the vehicle's crash flag after it.
LeaveReason classify_leave(const world::Referee& referee, double corridor_half_width_m,
                           const Eigen::Vector3d& before, const Eigen::Vector3d& after, bool crashed,
                           int next_gate, const world::Referee::Event& event);

// What one physics step did.
struct StepEvents {
  bool crashed_now = false;                   // the vehicle crashed during this step
  Eigen::Vector3d crash_position = Eigen::Vector3d::Zero();
  world::Referee::Event referee;              // the referee's event of this step
  LeaveReason left_track = LeaveReason::None;  // != None: not on track after this step
};

struct Observation {
  uint64_t time_us = 0;  // simulated time after the last step
  const physics::RigidState* state = nullptr;
  bool crashed = false;
  bool on_track = false;  // the referee's corridor flag now
  StepEvents last;        // events of the last step
  bool finished = false;  // the referee ended the race
};

class Episode;

class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  // After a firmware exchange, before the physics step (the state is the one sent).
  virtual void on_exchange(const Episode& episode, const bridge::FcRequest& request,
                           const bridge::FcResponse& answer) {
    (void)episode, (void)request, (void)answer;
  }
  // After a physics step (time_us() already advanced).
  virtual void on_step(const Episode& episode, const StepEvents& events) { (void)episode, (void)events; }
};

class Episode {
 public:
  explicit Episode(bridge::FcLink& link);
  ~Episode();
  Episode(const Episode&) = delete;
  Episode& operator=(const Episode&) = delete;

  // Uses options.pilot, camera, perception, condition, seed. Throws on an unknown pilot.
  void reset(const world::Track& track, const RaceOptions& options);
  // Observers are not owned and must outlive their use; reset() keeps them.
  void add_observer(EpisodeObserver& observer) { observers_.push_back(&observer); }
  void clear_observers() { observers_.clear(); }

  const StepEvents& step();
  Observation observation() const;

  // After leaving the track (a learner's choice; races never call it): the vehicle at rest on
  // the centerline at the referee's progress, but at least kPutBackBeforeGate_m before the
  // expected gate, heading along the track. The referee and the clock carry on (its 10 s gate
  // timeout still applies, so an episode always advances).
  static constexpr double kPutBackBeforeGate_m = 3.0;
  void put_back_on_track();

  uint64_t time_us() const { return t_us_; }
  bool finished() const { return referee_->finished(); }
  const world::Track& track() const { return track_; }
  const world::Centerline& centerline() const { return *centerline_; }
  const world::Referee& referee() const { return *referee_; }
  const physics::Quadrotor& quad() const { return *quad_; }
  const bridge::FcResponse& answer() const { return answer_; }
  bool on_track() const;
  // The latest camera tick: when and from where the pending waypoints (and frame) were taken.
  struct CameraTick {
    uint64_t time_us = 0;
    Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
    Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // body -> world
    Eigen::Vector3d velocity_world_m_s = Eigen::Vector3d::Zero();
    double progress_s = 0.0;  // the referee's progress along the centerline, m
  };
  const CameraTick& camera_tick() const { return camera_tick_; }
  // When the referee last put the vehicle back at rest at a missed gate; none before the first.
  std::optional<uint64_t> last_reset_us() const { return last_reset_us_; }

  // Accumulated over the episode (for RaceResult).
  int crashes() const { return crashes_; }
  double mean_speed_m_s() const { return steps_ ? speed_sum_ / static_cast<double>(steps_) : 0.0; }
  double max_speed_m_s() const { return max_speed_; }
  // With RaceOptions::truth_frames: camera frames flown on ground truth, and all camera frames.
  uint64_t truth_frames() const { return truth_frames_; }
  uint64_t camera_frames() const { return camera_frames_; }
  double on_track_fraction() const { return steps_ ? double(on_track_steps_) / double(steps_) : 0.0; }

 private:
  // Whether this camera frame, whose true waypoints are `truth`, is flown on them (truth_options_).
  bool flies_on_truth(const std::array<Eigen::Vector3d, 5>& truth);
  // The host perception network's waypoints for a camera frame (RaceOptions::host_perception_model).
  std::array<Eigen::Vector3d, 5> host_waypoints(const std::vector<uint8_t>& frame, const Eigen::Quaterniond& attitude);

  bridge::FcLink& link_;
  std::vector<EpisodeObserver*> observers_;
  world::Track track_;
  std::unique_ptr<world::Centerline> centerline_;
  std::unique_ptr<world::Referee> referee_;
  std::unique_ptr<physics::Quadrotor> quad_;  // fresh per reset (as a new race always was)
  std::vector<world::GateReach> gate_reach_;  // per referee gate: where a move can hit it
  std::unique_ptr<render::Camera> camera_;
  proto::PilotKind pilot_ = proto::PilotKind::Pid1;
  bool perception_ = false;
  std::unique_ptr<learn::PerceptionNetwork> host_perception_;  // RaceOptions::host_perception_model, loaded at reset
  std::optional<WaypointNoise> waypoint_noise_;
  TruthFrames truth_options_;
  std::optional<learn::Rng> truth_rng_;  // for TruthFrames::When::Random
  std::optional<uint64_t> last_reset_us_;  // when the referee last put the vehicle back (TruthFrames::AfterReset)
  bool truth_now_ = false;  // this camera frame's waypoints are the ground truth's (truth_options_)
  uint64_t truth_frames_ = 0, camera_frames_ = 0;

  uint64_t t_us_ = 0;
  uint64_t physics_step_us_ = kPhysicsStepUs;  // RaceOptions::physics
  uint64_t next_camera_k_ = 0;
  uint32_t fc_step_ = 0;
  bridge::FcResponse answer_;
  std::optional<std::array<Eigen::Vector3d, 5>> pending_waypoints_;
  std::vector<uint8_t> frame_;
  bool pending_frame_ = false;
  CameraTick camera_tick_{};
  StepEvents last_;

  int crashes_ = 0;
  double speed_sum_ = 0.0, max_speed_ = 0.0;
  uint64_t on_track_steps_ = 0, steps_ = 0;
};

}  // namespace cfn::eval
