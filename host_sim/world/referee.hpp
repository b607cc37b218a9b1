// The referee: the paper's race protocol (Müller, Li et al. 2019), run on simulated time.
//
//  - The race is track.laps laps; gates count in path order, lap after lap. The race starts at
//    start_time_s (default 0) with the vehicle at rest at path[0], heading along the track.
//  - A gate is passed when the move prev -> cur of one step crosses its plane forwards inside
//    its opening (segment_crosses_gate_opening) and the vehicle did not crash in that step.
//  - If the expected gate is not passed within kGateTimeout_s of the previous gate event (pass,
//    miss) or of the start, step() reports GateMissed at the first step with
//    t_s - last_event >= kGateTimeout_s: the gate counts as missed, resets += 1, and the clock
//    keeps running. The caller must then reset the vehicle at rest at reset_position (that
//    gate's centre) heading reset_yaw_rad (along the track), and pass that position as `prev`
//    of the next step. The referee then expects the following gate, with 10 s from the reset,
//    and its progress s jumps to the missed gate's s.
//  - The race ends with the last gate of the last lap, passed or missed: that step returns
//    Finished (Event::passed tells which; no reset is needed). Later steps return None.
//  - Score: passed / total gates (gates per lap * laps), Time = t_s of the finishing step
//    (until then, of the latest step), Resets = missed gates.
#pragma once

#include "host_sim/world/centerline.hpp"
#include "host_sim/world/gate.hpp"
#include "host_sim/world/track.hpp"

#include <Eigen/Core>

#include <vector>

namespace cfn::world {

inline constexpr double kGateTimeout_s = 10.0;
// Times are compared with this slack so that t = k * dt summed in double still hits 10 s
// at the intended step rather than one step late.
inline constexpr double kTimeSlack_s = 1e-9;

struct Score {
  int passed = 0;
  int total = 0;
  double time_s = 0.0;
  int resets = 0;
  double fraction() const { return total > 0 ? static_cast<double>(passed) / total : 0.0; }
};

class Referee {
 public:
  struct Event {
    enum Kind { None, GatePassed, GateMissed, Finished };
    Kind kind = None;
    int gate = -1;  // gate index of the pass / miss (Finished: the last gate)
    int lap = -1;   // 0-based lap of that gate
    bool passed = false;  // GatePassed: true; GateMissed: false; Finished: the last gate's fate
    Eigen::Vector3d reset_position = Eigen::Vector3d::Zero();  // GateMissed only
    double reset_yaw_rad = 0.0;                                 // GateMissed only
  };

  // Keeps references: track and centerline must outlive the referee.
  Referee(const Track& track, const Centerline& centerline, double start_time_s = 0.0);

  // One physics step: the vehicle moved from prev to cur, arriving at time t_s (s).
  // `crashed`: the vehicle crashed during this step (a gate frame or post, the ground); a
  // crossing of the opening then does not count: it is no pass, and the gate's 10 s run on.
  Event step(double t_s, const Eigen::Vector3d& prev, const Eigen::Vector3d& cur, bool crashed = false);

  bool finished() const { return finished_; }
  Score score() const;
  int next_gate() const { return next_gate_; }   // gate index expected next
  int lap() const { return lap_; }               // 0-based; == laps once finished
  double progress_s() const { return progress_s_; }  // arc length, windowed projection
  const std::vector<Gate>& gates() const { return gates_; }

  // Inside the corridor: distance to the centerline (projected near progress_s()) <=
  // corridor_half_width_m, above the ground (z > 0), and not crashed.
  bool on_track(const Eigen::Vector3d& pos, bool crashed) const;

 private:
  const Track& track_;
  const Centerline& centerline_;
  std::vector<Gate> gates_;
  int next_gate_ = 0;
  int lap_ = 0;
  int passed_ = 0;
  int resets_ = 0;
  double last_event_t_s_;
  double time_s_;
  double progress_s_ = 0.0;
  bool finished_ = false;
  // The last projection, for step() and on_track(): a step asks for several with one position
  // (the referee's progress, then the corridor test of the episode, its leave classifier and the
  // observers, with the progress just found as the hint). A projection is a pure function of the
  // position and the hint's anchor (Centerline::project_anchor), so the answer is reused while
  // both are the same: once a step when the vehicle stays in one table interval, and for every
  // repeated on_track() (a referee belongs to one thread).
  double project(const Eigen::Vector3d& pos, double s_hint) const;
  mutable bool projection_cached_ = false;
  mutable Eigen::Vector3d projection_pos_{Eigen::Vector3d::Zero()};
  mutable std::size_t projection_anchor_ = 0;
  mutable double projection_s_ = 0.0;
  mutable bool projection_has_distance_ = false;  // on_track()'s distance to the centerline, for projection_s_
  mutable double projection_distance_m_ = 0.0;
};

}  // namespace cfn::world
