#include "host_sim/eval/race.hpp"

#include "host_sim/eval/episode.hpp"
#include "host_sim/eval/flight_log.hpp"
#include "host_sim/eval/number_text.hpp"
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
#include <optional>
#include <stdexcept>

namespace cfn::eval {
namespace {

std::string format_event(const world::Referee::Event& e) {
  switch (e.kind) {
    case world::Referee::Event::GatePassed: return "pass:" + std::to_string(e.gate);
    case world::Referee::Event::GateMissed: return "miss:" + std::to_string(e.gate);
    // The last gate's fate, named: "finish:pass:7" or "finish:miss:7".
    case world::Referee::Event::Finished:
      return std::string("finish:") + (e.passed ? "pass:" : "miss:") + std::to_string(e.gate);
    default: return "";
  }
}

// The flight log: one row per firmware exchange (the state sent, the firmware's answer, the
// events of the physics steps since the previous row), and a last row when the final step
// brought an event.
class FlightLogObserver : public EpisodeObserver {
 public:
  FlightLogObserver(FlightLog& log, std::vector<PlotSample>& samples) : log_(log), samples_(samples) {}

  void on_exchange(const Episode& ep, const bridge::FcRequest& req, const bridge::FcResponse&) override {
    write_row(ep, req.time_us);
  }
  void on_step(const Episode&, const StepEvents& ev) override {
    if (ev.crashed_now) append("crash");
    if (ev.referee.kind != world::Referee::Event::None) append(format_event(ev.referee));
  }
  // The step that ended the race (its last gate) has not been logged yet.
  void finish(const Episode& ep) {
    if (!pending_event_.empty()) write_row(ep, ep.time_us());
  }

 private:
  void append(const std::string& text) { pending_event_ += pending_event_.empty() ? text : ";" + text; }
  void write_row(const Episode& ep, uint64_t row_time_us) {
    const physics::RigidState& st = ep.quad().state();
    FlightLogRow row;
    row.time_us = row_time_us;
    row.position_m = st.position_m;
    row.attitude = st.attitude;
    row.velocity_world_m_s = st.velocity_world_m_s;
    row.sticks = ep.answer().sticks;
    row.motors = ep.answer().motors;
    row.mode = ep.answer().mode;
    row.failsafe_flags = ep.answer().failsafe_flags;
    row.on_track = ep.on_track();
    row.event = pending_event_;
    pending_event_.clear();
    log_.write(row);
    samples_.push_back({st.position_m, st.velocity_world_m_s.norm(), row.on_track});
  }

  FlightLog& log_;
  std::vector<PlotSample>& samples_;  // the plot's samples are the log's rows
  std::string pending_event_;
};

// The plot's marks: crash positions and missed gates.
class PlotMarksObserver : public EpisodeObserver {
 public:
  void on_step(const Episode& ep, const StepEvents& ev) override {
    if (ev.crashed_now) marks.crashes.push_back(ev.crash_position);
    if (ev.referee.kind == world::Referee::Event::GateMissed) {
      marks.missed_gates.push_back(ep.referee().gates()[static_cast<size_t>(ev.referee.gate)].center);
    }
  }
  PlotMarks marks;
};

// RaceOptions::on_camera_frame: every exchange that carried a camera tick's waypoints.
class CameraSampleObserver : public EpisodeObserver {
 public:
  explicit CameraSampleObserver(const std::function<void(const CameraSample&)>& fn) : fn_(fn) {}
  void on_exchange(const Episode& ep, const bridge::FcRequest& req, const bridge::FcResponse& answer) override {
    if (!req.waypoints_body) return;
    CameraSample cs;
    cs.time_us = req.time_us;
    cs.frame = req.camera_frame;
    cs.waypoints_body = *req.waypoints_body;
    const auto rp = roll_pitch_rad(req.attitude);
    cs.roll_rad = rp[0];
    cs.pitch_rad = rp[1];
    cs.velocity_body_m_s = req.velocity_body_m_s;
    cs.sticks = answer.sticks;
    cs.on_track = ep.on_track();
    const Episode::CameraTick& tick = ep.camera_tick();  // where the frame was taken
    cs.frame_time_us = tick.time_us;
    cs.position_m = tick.position_m;
    cs.attitude = tick.attitude;
    cs.velocity_world_m_s = tick.velocity_world_m_s;
    cs.progress_s = tick.progress_s;
    cs.last_reset_us = ep.last_reset_us();
    fn_(cs);
  }

 private:
  const std::function<void(const CameraSample&)>& fn_;
};

}  // namespace

std::array<double, 2> roll_pitch_rad(const Eigen::Quaterniond& attitude) {
  const Eigen::Matrix3d r = attitude.normalized().toRotationMatrix();
  // Row 2 of R = Rz(yaw) Ry(pitch) Rx(roll): (-sin p, sin r cos p, cos r cos p).
  return {std::atan2(r(2, 1), r(2, 2)), -std::asin(std::clamp(r(2, 0), -1.0, 1.0))};
}

namespace {
// The number after `prefix` in `text`, if `text` starts with it and the rest is one number; NaN
// when the rest is not a number (the caller's range check then refuses it).
std::optional<double> number_after(const std::string& text, const std::string& prefix) {
  if (text.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  return parse_whole_double(text.substr(prefix.size())).value_or(std::nan(""));
}
}  // namespace

const char* physics_step_name(PhysicsStep p) {
  switch (p) {
    case PhysicsStep::Rk2Every1ms: return "rk2-1ms";
    case PhysicsStep::Rk3Every2ms: return "rk3-2ms";
  }
  return "?";
}

PhysicsStep parse_physics_step(const std::string& name) {
  for (const PhysicsStep p : {PhysicsStep::Rk2Every1ms, PhysicsStep::Rk3Every2ms}) {
    if (name == physics_step_name(p)) return p;
  }
  throw std::invalid_argument("--physics: expected rk3-2ms (the default) or rk2-1ms (got '" + name + "')");
}

TruthFrames parse_truth_frames(const std::string& text) {
  TruthFrames t;
  const std::string view = "out-of-view";
  if (text == "never") return t;
  if (text == view) {
    t.when = TruthFrames::When::OutOfView;
    return t;
  }
  if (text.size() == view.size() + 2 && text.compare(0, view.size() + 1, view + ":") == 0 && text.back() >= '1' &&
      text.back() <= '5') {
    t.when = TruthFrames::When::OutOfView;
    t.waypoint = text.back() - '0';
    return t;
  }
  if (const auto share = number_after(text, "random:")) {
    if (!(*share >= 0.0 && *share <= 1.0))
      throw std::invalid_argument("--truth-when random:P needs a share P in [0, 1] (got '" + text + "')");
    t.when = TruthFrames::When::Random;
    t.share = *share;
    return t;
  }
  if (const auto seconds = number_after(text, "after-reset:")) {
    if (!(*seconds > 0.0 && *seconds < 1e6))
      throw std::invalid_argument("--truth-when after-reset:S needs a time S > 0 in seconds (got '" + text + "')");
    t.when = TruthFrames::When::AfterReset;
    t.seconds = *seconds;
    return t;
  }
  throw std::invalid_argument(
      "--truth-when: expected never, out-of-view, out-of-view:N (N = 1-5), random:P or after-reset:S (got '" + text +
      "')");
}

RaceResult run_race(const RaceOptions& opt, bridge::FcLink& link) {
  if (!opt.faults.empty()) {  // fly the same race through the fault-injecting decorator
    bridge::FaultInjectingLink injected(link, opt.faults);
    RaceOptions plain = opt;
    plain.faults.clear();
    return run_race(plain, injected);
  }
  const world::Track track = world::load_track(opt.track_file);
  Episode episode(link);
  episode.reset(track, opt);

  const std::string name = opt.run_name.empty() ? track.name + "-" + opt.pilot : opt.run_name;
  RaceResult result;
  result.track = track.name;
  result.pilot = opt.pilot;
  result.flight_log = opt.out_dir / (name + ".csv");
  result.plot = opt.out_dir / (name + ".png");
  FlightLog log(result.flight_log);
  link.begin_run(result.flight_log);

  std::vector<PlotSample> samples;
  FlightLogObserver log_rows(log, samples);
  PlotMarksObserver plot_marks;
  std::optional<CameraSampleObserver> camera_samples;
  if (opt.on_camera_frame) camera_samples.emplace(opt.on_camera_frame);
  if (camera_samples) episode.add_observer(*camera_samples);
  episode.add_observer(log_rows);
  episode.add_observer(plot_marks);

  Progress progress("race " + name);
  const auto wall_start = std::chrono::steady_clock::now();
  const uint64_t limit_us = static_cast<uint64_t>(opt.time_limit_s * 1e6);
  while (episode.time_us() < limit_us && !episode.finished()) {
    const uint64_t t_us = episode.time_us();
    try {
      episode.step();
    } catch (const std::exception& e) {
      log.close_incomplete(e.what());  // what was flown is kept, marked as cut short
      throw;
    }
    if (progress.enabled() && (t_us % 100000 == 0)) {
      const auto sc = episode.referee().score();
      char status[160];
      const double wall = seconds_since(wall_start);
      const double t_s = episode.time_us() * 1e-6;
      std::snprintf(status, sizeof status, "t=%6.1f s  lap %d  gates %d/%d  resets %d  %.0fx real time",
                    t_s, episode.referee().lap() + 1, sc.passed, sc.total, sc.resets,
                    wall > 0 ? t_s / wall : 0.0);
      progress.update(status);
    }
  }
  progress.finish();
  log_rows.finish(episode);
  if (opt.truth_frames.on())
    log.comment("truth frames: " + std::to_string(episode.truth_frames()) + " of " +
                std::to_string(episode.camera_frames()) + " camera frames");

  const auto sc = episode.referee().score();
  result.gates_passed = sc.passed;
  result.gates_total = sc.total;
  result.resets = sc.resets;
  result.time_s = sc.time_s;
  result.crashes = episode.crashes();
  result.max_speed_m_s = episode.max_speed_m_s();
  result.mean_speed_m_s = episode.mean_speed_m_s();
  result.on_track_fraction = episode.on_track_fraction();
  result.wall_s = seconds_since(wall_start);

  if (!episode.finished() && opt.time_limit_ends_race) {
    result.finished = false;
    log.close_incomplete("time limit reached (time_limit_ends_race)");
    return result;
  }
  if (!episode.finished()) {
    log.close_incomplete("time limit reached before the race ended");
    throw std::runtime_error("race " + name + ": time limit of " +
                             std::to_string(opt.time_limit_s) + " s reached before the race ended");
  }
  log.close_complete();

  char title[200];
  std::snprintf(title, sizeof title, "%s   score %d/%d   time %.2f s   resets %d",  // name: <track>-<policy>
                name.c_str(), sc.passed, sc.total, sc.time_s, sc.resets);
  write_trajectory_png(result.plot, plot_track_of(track, episode.centerline(), episode.referee().gates()),
                       samples, plot_marks.marks, title, opt.plot_speed_scale_m_s);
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
