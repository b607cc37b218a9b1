// One race: a track flown by the firmware (through an FcLink) in the Simbody simulator, judged
// by the referee, in lockstep on simulated time: physics and firmware at 500 Hz (physics at
// 1 kHz with --physics rk2-1ms), camera at 60 Hz. Writes the flight log (CSV) and the top-down
// trajectory plot (PNG). run_race is a thin driver over the steppable Episode
// (host_sim/eval/episode.hpp) with the flight log, the plot and on_camera_frame as its observers.
#pragma once

#include "host_sim/bridge/fault_injection.hpp"
#include "host_sim/bridge/fc_link.hpp"
#include "host_sim/eval/waypoint_noise.hpp"
#include "host_sim/render/camera.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace cfn::eval {

// One camera-rate tick (60 Hz) as a dataset recorder sees it, after the firmware answered the
// request that carried this tick's waypoints (and frame).
struct CameraSample {
  uint64_t time_us = 0;
  const std::vector<uint8_t>* frame = nullptr;       // 64x48 gray, row-major; null: camera off
  std::array<Eigen::Vector3d, 5> waypoints_body{};   // ground truth, body FLU, m
  double roll_rad = 0.0, pitch_rad = 0.0;            // Z-Y-X Euler, FLU (pitch > 0 nose down)
  Eigen::Vector3d velocity_body_m_s = Eigen::Vector3d::Zero();
  std::array<double, 4> sticks{};                    // TAER the pilot answered with
  bool on_track = false;                             // the referee's flag at that moment
  // The camera tick at which the frame and the waypoints were taken: its time, the vehicle's
  // pose and velocity and the referee's progress, so that a recorder can render other views of
  // that moment (perturbed views, End2End's corrective labels).
  uint64_t frame_time_us = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // body -> world
  Eigen::Vector3d velocity_world_m_s = Eigen::Vector3d::Zero();
  double progress_s = 0.0;                           // referee progress along the centerline, m
  // When the referee last put the vehicle back at rest at a missed gate (Episode::last_reset_us).
  std::optional<uint64_t> last_reset_us;
};

// With perception, a diagnostic: the camera frames on which the firmware gets the ground-truth
// waypoints instead of the network's (the request's waypoint source switches for that frame).
// Never: none (a plain perception flight). OutOfView: the frames in which a true waypoint lies
// outside the camera's image (render::in_image): waypoint `waypoint` (1-5), or any of the five
// when it is 0. Random: each frame with probability `share`, drawn from the race seed (the
// control for OutOfView at the same share). AfterReset: the frames taken less than `seconds`
// after the referee put the vehicle back at rest at a missed gate (not the race's start). The
// flight log ends with a comment line giving the count ("# truth frames: K of N camera frames").
struct TruthFrames {
  enum class When { Never, OutOfView, Random, AfterReset };
  When when = When::Never;
  double share = 0.0;  // for Random, in [0, 1]
  int waypoint = 0;    // for OutOfView: 1-5, or 0 = any
  double seconds = 0.0;  // for AfterReset, > 0
  bool on() const { return when != When::Never; }
};
// Parses never | out-of-view | out-of-view:N (N = 1-5) | random:P (P in [0, 1]) |
// after-reset:S (S > 0 seconds); throws std::invalid_argument quoting the text otherwise.
TruthFrames parse_truth_frames(const std::string& text);

// How a race steps the physics (docs/physics.md, "Integration"): one RungeKutta3 step per 2 ms
// firmware step, the default since 2026-12-25, on which every current result was flown and
// every shipped CFN learned (70x more accurate on the test manoeuvre than the step before it,
// and faster races, docs/performance.md); or Simbody's RungeKutta2 every 1 ms, the default
// until then, on which the older results and the shipped perception network's recordings were
// flown (docs/results.md, "The races' physics step since 2026-12-25").
enum class PhysicsStep { Rk2Every1ms, Rk3Every2ms };
inline constexpr PhysicsStep kDefaultPhysics = PhysicsStep::Rk3Every2ms;
const char* physics_step_name(PhysicsStep p);  // "rk2-1ms", "rk3-2ms"
// Throws std::invalid_argument naming the accepted values.
PhysicsStep parse_physics_step(const std::string& name);

struct RaceOptions {
  std::filesystem::path track_file;
  PhysicsStep physics = kDefaultPhysics;
  std::string pilot = "pid1";         // pid1 | pid2 | cfn
  std::string condition = "grass";    // camera condition (used when the camera runs)
  render::NetworkInput camera_input = render::kShippedPerceptionInput;  // the frame's single channel
  // The camera's up-tilt (render::CameraParams::uptilt_deg). A perception network reads the
  // views it was trained on: flying one at another tilt than its frames were recorded with is
  // an experiment, not a race (docs/training.md, "A camera tilted further up").
  double camera_uptilt_deg = render::kShippedCameraUptiltDeg;
  // The camera's supersampling (render::CameraParams::supersample): fewer internal pixels, a
  // faster race, edges less anti-aliased. Like the tilt, another value than the shipped
  // network's is an experiment (docs/performance.md, "The camera at two times supersampling").
  int camera_supersample = render::kShippedSupersample;
  bool camera = false;                // render the onboard camera at 60 Hz
  bool perception = false;            // the firmware's perception CNN finds the waypoints in
                                      // the camera frames (implies camera); else ground truth
  std::filesystem::path out_dir = "out";
  std::string run_name;               // default: <track>-<pilot>
  double time_limit_s = 600.0;        // safety net; the referee ends a race long before
  uint64_t seed = 1;
  bool show_progress = true;          // only ever drawn on a terminal
  // Optional: called at every camera tick (also when the camera is off; then frame is null).
  std::function<void(const CameraSample&)> on_camera_frame;
  // true: reaching time_limit_s ends the race normally (RaceResult::finished = false) instead
  // of throwing; for recording a few seconds of flight.
  bool time_limit_ends_race = false;
  // Top of the plot's speed colour scale (m/s); 0: the race's own max speed rounded up to 5.
  double plot_speed_scale_m_s = 0.0;
  // Faults injected into the flight (bridge::FaultInjectingLink around the given link).
  std::vector<bridge::Fault> faults;
  // Error added to the ground-truth waypoints sent to the firmware (a pilot's tolerance to
  // waypoint error; waypoint_noise.hpp). Not with perception. Seeded by `seed`. Observers that
  // read the request see the noisy waypoints.
  WaypointNoiseOptions waypoint_noise;
  TruthFrames truth_frames;  // with perception: the frames flown on ground truth (above)
  // A diagnostic: a float perception network (a trainer's .cfnm file) run on the host on each
  // camera frame, its waypoints sent to the firmware in place of the true ones (the request's
  // ground-truth source, so the pilots fly them as the firmware's own CNN's). Any architecture
  // the trainer has (learn::perception_architecture), also one the firmware cannot run; the
  // firmware's int8 network (`perception`) is what the product flies. Implies the camera; not
  // with perception, waypoint noise or truth frames. "" = off.
  std::filesystem::path host_perception_model;
  std::string host_perception_arch = "spec";
};

struct RaceResult {
  std::string track, pilot;
  int gates_passed = 0, gates_total = 0, resets = 0, crashes = 0;
  double time_s = 0.0;
  double score() const { return gates_total ? double(gates_passed) / gates_total : 0.0; }
  double mean_speed_m_s = 0.0, max_speed_m_s = 0.0;
  double on_track_fraction = 0.0;
  std::filesystem::path flight_log, plot;
  double wall_s = 0.0;  // for the real-time factor only; never part of the result rows
  bool finished = true;  // false only when time_limit_ends_race stopped it
};

// Roll and pitch (rad) of a body->world attitude, Z-Y-X Euler in FLU as firmware/core/math/quat.hpp
// defines them: roll > 0 left side up, pitch > 0 nose down.
std::array<double, 2> roll_pitch_rad(const Eigen::Quaterniond& attitude);

// Flies the race; `link` is the flight controller (in-process or over the bus).
RaceResult run_race(const RaceOptions& options, bridge::FcLink& link);

// The standard result row: `track  pilot  score  passed/total  time  resets`.
std::string result_header();
std::string result_row(const RaceResult& r);

}  // namespace cfn::eval
