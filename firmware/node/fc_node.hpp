// The flight controller as a node on the bus: wire messages in, one core step per clock tick,
// wire messages out. This is the "module" layer of the firmware (PX4 style: it only wires
// messages to the core's maths). It is freestanding and obeys the firmware rules, so the same
// node runs linked into the host (InProcessLink), inside fc_sil over CAN, under replay of a
// recorded bus log, and on a real flight controller.
//
// Semantics (a lockstep that survives a lossy bus: steps are identified by their number):
//  - Imu, StateEstimate, GroundTruthWaypoints, CameraFrame and ModeCommand carry the step they
//    belong to. An input for a step already flown is stale and ignored (counted); otherwise it is
//    stored and counts as fresh for the tick of its own step only.
//  - on_clock(tick):
//      * tick.step == the last step flown: a repeat (the host lost part of the answer and asked
//        again). The same answer is returned again, nothing is stepped (repeated_steps).
//      * tick.step < the last step flown: stale or replayed; refused, nullptr (stale_steps).
//      * an input named in tick.inputs is not held for this step: refused, nullptr, nothing
//        changes (incomplete_steps); the host re-sends the step.
//      * otherwise the FlightController steps once at the tick's time and the answer is returned:
//        the MotorCommand (echoing the step) and, every kTelemetryDivider-th step number, the
//        telemetry.
//    So a dropped, duplicated, reordered or delayed frame never changes the flight: the step is
//    flown once, with exactly the inputs the host sent for it.
//  - Clock loss: a tick whose time jumps more than kClockLossLimitUs past the previous one sets
//    kFailsafeClockLost in the status (latched until the next ModeCommand re-arms); the core's
//    own stale-input failsafe then levels, descends and disarms (firmware/core/fc).
//  - Mode: ModeCommand{arm, pilot} maps to fc::Mode Pid1 / Pid2 / Cfn; unarmed is Disarmed.
//    The Cfn slot flies the int8 CFN compiled into firmware/weights (unless the given config
//    already links another network).
//  - Waypoints: with WaypointSource::GroundTruth they come from GroundTruthWaypoints; with
//    WaypointSource::Perception the int8 perception CNN infers them from each new CameraFrame
//    (and GroundTruthWaypoints are ignored). Each frame's answer is flown as it is until the
//    next frame, unless Networks::perception_filter is enabled: then the answers go through a
//    WaypointFilter, predicted every step, corrected by each frame, and flown as fresh for up
//    to its coast limit after the last frame; a new ModeCommand that changes arming, pilot or
//    source restarts it.
#pragma once

#include "firmware/core/fc/flight_controller.hpp"
#include "firmware/core/nn/network.hpp"
#include "firmware/core/pilot/waypoint_filter.hpp"
#include "firmware/node/network_pilots.hpp"
#include "shared/protocol/messages.hpp"

#include <array>
#include <cstdint>

namespace cfn::node {

inline constexpr std::uint64_t kClockLossLimitUs = 100000;  // 100 ms of simulated time
inline constexpr std::uint32_t kTelemetryDivider = 5;       // 500 Hz steps -> 100 Hz telemetry

// The int8 networks a node flies: null means the weights compiled into firmware/weights; else
// a model the caller keeps alive for the node's lifetime (a run-time weights file,
// firmware/core/nn/model_blob.hpp).
// perception_filter: how the perception waypoints are carried between and across frames
// (firmware/core/pilot/waypoint_filter.hpp); off keeps each frame's answer as it is.
struct Networks {
  const nn::PerceptionModel* perception = nullptr;
  const nn::CfnModel* cfn = nullptr;
  pilot::WaypointFilterConfig perception_filter{};
};

struct Answer {
  proto::MotorCommand motors;
  bool repeat = false;          // the answer of a step flown before, returned again
  bool telemetry_due = false;
  proto::PilotTelemetry telemetry;
  fc::Telemetry core;  // the core's full telemetry of this step (not on the wire)
};

class FcNode {
 public:
  explicit FcNode(const fc::Config& config, const Networks& networks = {});
  FcNode(const FcNode&) = delete;             // the Cfn slot points into this node
  FcNode& operator=(const FcNode&) = delete;

  void on_message(const proto::Imu& msg);
  void on_message(const proto::StateEstimate& msg);
  void on_message(const proto::GroundTruthWaypoints& msg);
  void on_message(const proto::CameraFrame& msg);
  void on_message(const proto::ModeCommand& msg);

  // One firmware step; nullptr when the tick is refused (stale, or its inputs incomplete).
  const Answer* on_clock(const proto::ClockTick& tick);
  // The host said its run is over (ModeCommand::end_of_run).
  bool run_ended() const { return run_ended_; }

  // The heartbeat; rx_errors / decode_errors are filled in by the transport layer that owns
  // the reassembler (see FcNodeFrames in firmware/node/fc_node_frames.hpp).
  proto::FirmwareStatus status() const;
  std::uint32_t steps() const { return steps_; }
  const proto::CameraFrame& last_camera_frame() const { return camera_; }
  bool camera_fresh() const { return camera_fresh_; }
  std::uint32_t stale_inputs() const { return stale_inputs_; }

 private:
  static fc::Config with_networks(fc::Config config, CfnPilotState& cfn);
  // Perception mode: this step's waypoints from the camera frame (and the filter, when on).
  void perceive(std::uint64_t step_us, std::uint64_t now_us);

  CfnPilotState cfn_pilot_;       // declared before fc_: fc_'s Cfn slot points at it
  nn::Perception perception_;
  std::uint32_t perception_errors_ = 0;
  pilot::WaypointFilter filter_;
  std::uint64_t last_frame_us_ = 0;  // time of the last frame the filter took in
  fc::FlightController fc_;
  // Whether an input of this kind is held for `step` (stored, and tagged with that step).
  struct Held {
    bool have = false;
    std::uint32_t step = 0;
    bool for_step(std::uint32_t s) const { return have && step == s; }
  };
  // Stores an input's step tag; false (and counted) when the step was already flown.
  bool hold(Held& held, std::uint32_t step);

  fc::Input input_{};
  proto::ModeCommand mode_{};      // the mode in force
  proto::ModeCommand next_mode_{}; // the latest ModeCommand received, applied at its step
  Held imu_, estimate_, waypoints_, camera_held_, mode_held_;
  proto::CameraFrame camera_{};
  std::array<math::Vec3, proto::kWaypointCount> ground_truth_{};  // of waypoints_' step
  bool camera_fresh_ = false;
  bool run_ended_ = false;
  std::uint32_t stale_inputs_ = 0;
  std::uint32_t stale_steps_ = 0;
  std::uint32_t repeated_steps_ = 0;
  std::uint32_t incomplete_steps_ = 0;
  Answer answer_{};
  bool has_clock_ = false;
  proto::ClockTick last_tick_{};
  std::uint16_t node_flags_ = 0;
  std::uint32_t steps_ = 0;
  std::uint32_t missed_steps_ = 0;
  std::uint64_t uptime_us_ = 0;
};

}  // namespace cfn::node
