// The host end of the lockstep over a CAN bus (fc_sil, or a firmware thread on the mem bus).
//
// One step: publish ModeCommand (first step and on change), Imu, StateEstimate,
// GroundTruthWaypoints and CameraFrame when the request has them, each tagged with the step,
// then the ClockTick last, whose `inputs` bits name what was sent. Then wait for the whole
// answer: the MotorCommand echoing this step, and the PilotTelemetry / FirmwareStatus of this
// step that its `parts` bits announce.
//
// Lossless over a lossy bus: when the answer is not complete after `retry_after` (wall time),
// the step's messages are sent again as new transfers, with the wait doubling up to
// `retry_max`. The firmware flies a step once, with exactly the inputs sent for it, and answers
// a repeated step with the same answer (firmware/node/fc_node.hpp). Wall time only decides when
// to ask again, never what is flown: however long either side stalls, the flight is the same.
// `answer_timeout` is a liveness bound (a peer that never comes back), not a step deadline, and
// `peer_exited` (set when this process started fc_sil) reports a dead child within one poll.
// Every frame sent and received is written to the candump recording, if one is open, stamped
// with the simulated time of the latest ClockTick (0 before the first), as `cfn can record`
// does.
#pragma once

#include "host_sim/bridge/fc_link.hpp"
#include "transport/bus.hpp"
#include "transport/candump.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace cfn::bridge {

struct HostMessages;  // host_sim/bridge/sim_messages.hpp

// The firmware did not answer in time (or never announced itself).
class FcTimeout : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// fc_sil exited while the host waited for it (its exit status is in the message).
class FcExited : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BusLinkOptions {
  std::chrono::milliseconds answer_timeout{60000};  // liveness: give up on a silent peer
  std::chrono::milliseconds connect_timeout{5000};  // first FirmwareStatus, wall time
  std::chrono::milliseconds retry_after{2};         // first re-send of an unanswered step
  std::chrono::milliseconds retry_max{50};          // the re-send interval doubles up to this
  bool wait_for_announce = true;  // before the first step, wait for fc_sil's FirmwareStatus
  // Write the host end's recording beside the flight log (begin_run). Off when fc_sil records
  // the firmware end itself (`cfn race --sil`), which is the one that replays a faulty bus
  // exactly; the host end holds what the host sent, re-sends included.
  bool record_host_end = true;
  // Polled while waiting: a description of how the peer ended ("fc_sil exited with status 1"),
  // or nullopt while it runs. Empty: the peer is not ours to watch (--sil-connect).
  std::function<std::optional<std::string>()> peer_exited;
};

// What the lockstep did to stay lossless, for the report after a SIL race.
struct LockstepCounters {
  std::uint64_t steps = 0;
  std::uint64_t retries = 0;         // steps sent again
  std::uint64_t stale_answers = 0;   // answers of earlier steps (late copies), ignored
};

class BusLink : public FcLink {
 public:
  BusLink(std::unique_ptr<transport::Bus> bus, BusLinkOptions options = {});
  ~BusLink() override;

  // Opens `<flight log without .csv>.candump.log` for the recording of this run.
  void begin_run(const std::filesystem::path& flight_log) override;
  // Records to `path` from now on (truncates it).
  void record_to(const std::filesystem::path& path);
  FcResponse step(const FcRequest& request) override;

  // Tells the firmware the run is over (fc_sil exits at once); also done by the destructor.
  void end_run();

  std::optional<proto::FirmwareStatus> last_status() const { return status_; }
  const LockstepCounters& lockstep() const { return lockstep_; }
  const proto::RxCounters& rx() const;
  transport::Bus& bus() { return *bus_; }
  std::uint64_t frames_sent() const { return frames_sent_; }
  std::uint64_t frames_received() const { return frames_received_; }
  const std::filesystem::path& recording() const { return recording_path_; }

 private:
  void connect();
  void send(const proto::Frame& frame);  // queues the frame (and records it)
  void flush();                          // hands the queued frames to the bus in one batch
  template <typename Msg>
  void publish(const Msg& msg);
  void on_frame(const transport::CanFrame& frame);
  void publish_step(const HostMessages& m, bool with_mode);
  bool answer_complete(std::uint32_t step, std::uint64_t time_us) const;
  void check_peer();

  std::unique_ptr<transport::Bus> bus_;
  BusLinkOptions options_;
  struct Rx;
  std::unique_ptr<Rx> rx_;  // reassembler for the firmware's subjects (~1 kB)
  std::filesystem::path recording_path_;
  std::ofstream recording_file_;
  std::unique_ptr<transport::CandumpWriter> recorder_;
  std::uint64_t stamp_us_ = 0;
  bool connected_ = false;
  std::optional<proto::ModeCommand> last_mode_;
  std::optional<proto::MotorCommand> motors_;
  std::optional<proto::PilotTelemetry> telemetry_;       // of the step being waited for
  std::optional<proto::FirmwareStatus> step_status_;     // of the step being waited for
  std::optional<proto::FirmwareStatus> status_;
  LockstepCounters lockstep_;
  bool ended_ = false;
  FcResponse last_{};
  uint32_t camera_frames_ = 0;
  proto::TransferIdCounter tid_[6];
  std::uint64_t frames_sent_ = 0, frames_received_ = 0;
  std::vector<transport::CanFrame> outgoing_;  // one step's frames, sent by flush()
};

// fc_sil as a child process of the host (`cfn race --sil`): started with `--can SPEC`, stopped
// (SIGTERM, then SIGKILL after 2 s) and reaped when this object goes away.
class FcSilProcess {
 public:
  // extra_args: further fc_sil options (e.g. --perception-model FILE).
  FcSilProcess(const std::filesystem::path& executable, const std::string& bus_spec,
               const std::vector<std::string>& extra_args = {});
  ~FcSilProcess();
  FcSilProcess(const FcSilProcess&) = delete;
  FcSilProcess& operator=(const FcSilProcess&) = delete;
  int pid() const { return pid_; }
  // Stops the child; its exit status (or 128 + signal). Idempotent.
  int stop();
  // Non-blocking: how the child ended ("fc_sil exited with status 1", "fc_sil was killed by
  // signal 9"), or nullopt while it runs.
  std::optional<std::string> exited();

 private:
  int pid_ = -1;
  int status_ = 0;
  std::optional<std::string> how_;
};

// `fc_sil` next to the running executable (`/proc/self/exe`), else throws naming where it looked.
std::filesystem::path find_fc_sil_next_to_self();

}  // namespace cfn::bridge
