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
  progress_s_ = project(cur, progress_s_);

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
  const double s = project(pos, progress_s_);
  if (!projection_has_distance_) {
    projection_distance_m_ = (pos - centerline_.position(s)).norm();
    projection_has_distance_ = true;
  }
  return projection_distance_m_ <= track_.corridor_half_width_m;
}

double Referee::project(const Eigen::Vector3d& pos, double s_hint) const {
  const std::size_t anchor = centerline_.project_anchor(s_hint);
  if (!projection_cached_ || pos != projection_pos_ || anchor != projection_anchor_) {
    projection_s_ = centerline_.project(pos, s_hint);
    projection_pos_ = pos;
    projection_anchor_ = anchor;
    projection_cached_ = true;
    projection_has_distance_ = false;
  }
  return projection_s_;
}

}  // namespace cfn::world
