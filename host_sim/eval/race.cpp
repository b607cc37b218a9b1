#include "host_sim/eval/race.hpp"

#include "host_sim/eval/flight_log.hpp"
#include "host_sim/eval/progress.hpp"
#include "host_sim/eval/scene.hpp"
#include "host_sim/eval/trajectory_plot.hpp"
#include "host_sim/physics/quadrotor.hpp"
#include "host_sim/render/camera.hpp"
#include "host_sim/world/referee.hpp"
#include "host_sim/world/track.hpp"
#include "host_sim/world/waypoints.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace cfn::eval {
namespace {

constexpr uint64_t kPhysicsStepUs = 1000;   // 1 kHz
constexpr uint64_t kFirmwareStepUs = 2000;  // 500 Hz
constexpr uint64_t kCameraHz = 60;

uint64_t camera_frame_time_us(uint64_t k) { return k * 1000000ull / kCameraHz; }

proto::PilotKind pilot_kind(const std::string& name) {
  if (name == "pid1") return proto::PilotKind::Pid1;
  if (name == "pid2") return proto::PilotKind::Pid2;
  if (name == "cfn") return proto::PilotKind::Cfn;
  throw std::runtime_error("unknown pilot '" + name + "' (expected pid1, pid2 or cfn)");
}

std::string format_event(const world::Referee::Event& e) {
  switch (e.kind) {
    case world::Referee::Event::GatePassed: return "pass:" + std::to_string(e.gate);
    case world::Referee::Event::GateMissed: return "miss:" + std::to_string(e.gate);
    case world::Referee::Event::Finished: return "finish";
    default: return "";
  }
}

}  // namespace

std::array<double, 2> roll_pitch_rad(const Eigen::Quaterniond& attitude) {
  const Eigen::Matrix3d r = attitude.normalized().toRotationMatrix();
  // Row 2 of R = Rz(yaw) Ry(pitch) Rx(roll): (-sin p, sin r cos p, cos r cos p).
  return {std::atan2(r(2, 1), r(2, 2)), -std::asin(std::clamp(r(2, 0), -1.0, 1.0))};
}

RaceResult run_race(const RaceOptions& opt, bridge::FcLink& link) {
  const world::Track track = world::load_track(opt.track_file);
  const world::Centerline centerline(track.points());
  world::Referee referee(track, centerline);
  const std::vector<world::Gate>& gates = referee.gates();
  const proto::PilotKind pilot = pilot_kind(opt.pilot);

  physics::Quadrotor quad;
  const Eigen::Vector3d start = track.path.front().pos;
  quad.reset(start, world::heading_yaw_rad(centerline.tangent(0.0)));

  std::unique_ptr<render::Camera> camera;
  if (opt.camera || opt.perception) {
    camera = std::make_unique<render::Camera>(scene_of(track, centerline, gates),
                                              render::CameraParams{},
                                              render::parse_condition(opt.condition), opt.seed);
  }

  const std::string name = opt.run_name.empty() ? track.name + "-" + opt.pilot : opt.run_name;
  RaceResult result;
  result.track = track.name;
  result.pilot = opt.pilot;
  result.flight_log = opt.out_dir / (name + ".csv");
  result.plot = opt.out_dir / (name + ".png");
  FlightLog log(result.flight_log);
  link.begin_run(result.flight_log);

  Progress progress("race " + name);
  const auto wall_start = std::chrono::steady_clock::now();

  std::vector<PlotSample> samples;
  PlotMarks marks;
  bridge::FcResponse answer;
  std::optional<std::array<Eigen::Vector3d, 5>> pending_waypoints;
  std::vector<uint8_t> frame;
  bool pending_frame = false;
  CameraSample pending_pose;  // the frame_* fields of the pending camera tick
  uint64_t next_camera_k = 0;
  uint32_t fc_step = 0;
  std::string pending_event;
  double speed_sum = 0.0;
  uint64_t on_track_steps = 0, steps = 0;

  // One flight-log row: the state at t_us, the firmware's latest answer, and the referee's
  // events since the previous row.
  auto write_row = [&](uint64_t row_time_us) {
    const physics::RigidState& st = quad.state();
    FlightLogRow row;
    row.time_us = row_time_us;
    row.position_m = st.position_m;
    row.attitude = st.attitude;
    row.velocity_world_m_s = st.velocity_world_m_s;
    row.sticks = answer.sticks;
    row.motors = answer.motors;
    row.mode = answer.mode;
    row.on_track = referee.on_track(st.position_m, quad.crashed());
    row.event = pending_event;
    pending_event.clear();
    log.write(row);
    samples.push_back({st.position_m, st.velocity_world_m_s.norm(), row.on_track});
  };

  const uint64_t limit_us = static_cast<uint64_t>(opt.time_limit_s * 1e6);
  uint64_t t_us = 0;
  for (; t_us < limit_us && !referee.finished(); t_us += kPhysicsStepUs) {
    const physics::RigidState& s = quad.state();

    // Camera rate: ground-truth waypoints (and the frame, when the camera runs).
    if (t_us >= camera_frame_time_us(next_camera_k)) {
      ++next_camera_k;
      pending_waypoints = world::ground_truth_waypoints(centerline, referee.progress_s(),
                                                        s.position_m, s.attitude);
      pending_pose.frame_time_us = t_us;
      pending_pose.frame_position_m = s.position_m;
      pending_pose.frame_attitude = s.attitude;
      pending_pose.frame_progress_s = referee.progress_s();
      if (camera) {
        const cv::Mat gray = camera->render_gray(s.position_m, s.attitude, t_us * 1e-6);
        frame.assign(gray.datastart, gray.dataend);
        pending_frame = true;
      }
    }

    // Firmware rate: one lockstep exchange.
    if (t_us % kFirmwareStepUs == 0) {
      const physics::ImuReading imu = quad.imu();
      bridge::FcRequest req;
      req.time_us = t_us;
      req.step = fc_step++;
      req.gyro_body_rad_s = imu.gyro_rad_s;
      req.accel_body_m_s2 = imu.accel_m_s2;
      req.attitude = s.attitude;
      req.velocity_body_m_s = s.attitude.conjugate() * s.velocity_world_m_s;
      req.waypoints_body = pending_waypoints;
      req.camera_frame = pending_frame ? &frame : nullptr;
      req.pilot = pilot;
      req.waypoint_source =
          opt.perception ? proto::WaypointSource::Perception : proto::WaypointSource::GroundTruth;
      req.arm = true;
      try {
        answer = link.step(req);
      } catch (const std::exception& e) {
        log.close_incomplete(e.what());  // what was flown is kept, marked as cut short
        throw;
      }
      if (opt.on_camera_frame && pending_waypoints) {
        CameraSample cs = pending_pose;
        cs.time_us = t_us;
        cs.frame = pending_frame ? &frame : nullptr;
        cs.waypoints_body = *pending_waypoints;
        const auto rp = roll_pitch_rad(s.attitude);
        cs.roll_rad = rp[0];
        cs.pitch_rad = rp[1];
        cs.velocity_body_m_s = req.velocity_body_m_s;
        cs.sticks = answer.sticks;
        cs.on_track = referee.on_track(s.position_m, quad.crashed());
        opt.on_camera_frame(cs);
      }
      pending_waypoints.reset();
      pending_frame = false;

      write_row(t_us);
    }

    const Eigen::Vector3d before = quad.state().position_m;
    const bool was_crashed = quad.crashed();
    quad.step(answer.motors, kPhysicsStepUs * 1e-6);
    const Eigen::Vector3d after = quad.state().position_m;
    if (!quad.crashed()) {
      for (const auto& g : gates) {
        if (world::segment_hits_gate_frame(g, before, after, quad.params().body_radius_m)) {
          quad.crash();
          break;
        }
      }
    }
    if (quad.crashed() && !was_crashed) {
      ++result.crashes;
      marks.crashes.push_back(after);
      pending_event += pending_event.empty() ? "crash" : ";crash";
    }

    const double t_s = (t_us + kPhysicsStepUs) * 1e-6;
    const world::Referee::Event ev = referee.step(t_s, before, after);
    if (ev.kind != world::Referee::Event::None) {
      const std::string text = format_event(ev);
      pending_event += pending_event.empty() ? text : ";" + text;
    }
    if (ev.kind == world::Referee::Event::GateMissed) {
      marks.missed_gates.push_back(gates[static_cast<size_t>(ev.gate)].center);
      quad.reset(ev.reset_position, ev.reset_yaw_rad);
    }

    const double speed = quad.state().velocity_world_m_s.norm();
    speed_sum += speed;
    result.max_speed_m_s = std::max(result.max_speed_m_s, speed);
    on_track_steps += referee.on_track(quad.state().position_m, quad.crashed()) ? 1 : 0;
    ++steps;

    if (progress.enabled() && (t_us % 100000 == 0)) {
      const auto sc = referee.score();
      char status[160];
      const double wall = seconds_since(wall_start);
      std::snprintf(status, sizeof status, "t=%6.1f s  lap %d  gates %d/%d  resets %d  %.0fx real time",
                    t_s, referee.lap() + 1, sc.passed, sc.total, sc.resets,
                    wall > 0 ? t_s / wall : 0.0);
      progress.update(status);
    }
  }
  progress.finish();
  // The step that ended the race (its last gate) has not been logged yet.
  if (!pending_event.empty()) write_row(t_us);

  const auto sc = referee.score();
  result.gates_passed = sc.passed;
  result.gates_total = sc.total;
  result.resets = sc.resets;
  result.time_s = sc.time_s;
  result.mean_speed_m_s = steps ? speed_sum / static_cast<double>(steps) : 0.0;
  result.on_track_fraction = steps ? double(on_track_steps) / double(steps) : 0.0;
  result.wall_s = seconds_since(wall_start);

  if (!referee.finished() && opt.time_limit_ends_race) {
    result.finished = false;
    log.close_incomplete("time limit reached (time_limit_ends_race)");
    return result;
  }
  if (!referee.finished()) {
    log.close_incomplete("time limit reached before the race ended");
    throw std::runtime_error("race " + name + ": time limit of " +
                             std::to_string(opt.time_limit_s) + " s reached before the race ended");
  }
  log.close_complete();

  char title[200];
  std::snprintf(title, sizeof title, "%s  %s   score %d/%d   time %.2f s   resets %d",
                track.name.c_str(), opt.pilot.c_str(), sc.passed, sc.total, sc.time_s, sc.resets);
  write_trajectory_png(result.plot, plot_track_of(track, centerline, gates), samples, marks, title);
  return result;
}

std::string result_header() {
  return "| track | pilot | score | passed/total | time (s) | resets | mean speed (m/s) |\n"
         "|---|---|---|---|---|---|---|";
}

std::string result_row(const RaceResult& r) {
  char line[200];
  std::snprintf(line, sizeof line, "| %s | %s | %.3f | %d/%d | %.2f | %d | %.1f |", r.track.c_str(),
                r.pilot.c_str(), r.score(), r.gates_passed, r.gates_total, r.time_s, r.resets,
                r.mean_speed_m_s);
  return line;
}

}  // namespace cfn::eval
