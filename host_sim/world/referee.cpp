#include "host_sim/world/referee.hpp"

namespace cfn::world {

Referee::Referee(const Track& track, const Centerline& centerline, double start_time_s)
    : track_(track),
      centerline_(centerline),
      gates_(make_gates(track, centerline)),
      last_event_t_s_(start_time_s),
      time_s_(start_time_s) {
  if (gates_.empty()) throw TrackError(track.name + ": path: has no gate");
}

Score Referee::score() const {
  Score s;
  s.passed = passed_;
  s.total = static_cast<int>(gates_.size()) * track_.laps;
  s.time_s = time_s_;
  s.resets = resets_;
  return s;
}

Referee::Event Referee::step(double t_s, const Eigen::Vector3d& prev, const Eigen::Vector3d& cur,
                             bool crashed) {
  Event ev;
  if (finished_) return ev;
  time_s_ = t_s;
  progress_s_ = centerline_.project(cur, progress_s_);

  const Gate& gate = gates_[static_cast<std::size_t>(next_gate_)];
  ev.gate = gate.index;
  ev.lap = lap_;
  if (!crashed && segment_crosses_gate_opening(gate, prev, cur)) {
    ev.kind = Event::GatePassed;
    ev.passed = true;
    ++passed_;
  } else if (t_s - last_event_t_s_ >= kGateTimeout_s - kTimeSlack_s) {
    ev.kind = Event::GateMissed;
    ev.passed = false;
    ev.reset_position = gate.center;
    ev.reset_yaw_rad = heading_yaw_rad(gate.normal);
    ++resets_;
    progress_s_ = gate.s;
  } else {
    ev.gate = -1;
    ev.lap = -1;
    return ev;
  }
  last_event_t_s_ = t_s;
  if (++next_gate_ == static_cast<int>(gates_.size())) {
    next_gate_ = 0;
    ++lap_;
  }
  if (lap_ >= track_.laps) {
    finished_ = true;
    ev.kind = Event::Finished;
    ev.reset_position = Eigen::Vector3d::Zero();
    ev.reset_yaw_rad = 0.0;
  }
  return ev;
}

bool Referee::on_track(const Eigen::Vector3d& pos, bool crashed) const {
  if (crashed || !(pos.z() > 0.0)) return false;
  if (!corridor_cached_ || pos != corridor_pos_ || progress_s_ != corridor_hint_s_) {
    corridor_s_ = centerline_.project(pos, progress_s_);
    corridor_pos_ = pos;
    corridor_hint_s_ = progress_s_;
    corridor_cached_ = true;
  }
  return (pos - centerline_.position(corridor_s_)).norm() <= track_.corridor_half_width_m;
}

}  // namespace cfn::world
