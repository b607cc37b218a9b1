// The host end of the lockstep over a CAN bus (fc_sil, or a firmware thread on the mem bus).
//
// One step: publish ModeCommand (first step and on change), Imu, StateEstimate,
// GroundTruthWaypoints and CameraFrame when the request has them, then the ClockTick last; then
// wait (wall time, `answer_timeout`) for the MotorCommand whose step_echo is this step. The
// firmware's PilotTelemetry and FirmwareStatus of that step arrive before it and are kept.
// Every frame sent and received is written to the candump recording, if one is open, stamped
// with the simulated time of the latest ClockTick (0 before the first), as `cfn can record`
// does.
#pragma once

#include "host_sim/bridge/fc_link.hpp"
#include "transport/bus.hpp"
#include "transport/candump.hpp"

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace cfn::bridge {

// The firmware did not answer in time (or never announced itself).
class FcTimeout : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BusLinkOptions {
  std::chrono::milliseconds answer_timeout{2000};   // per step, wall time
  std::chrono::milliseconds connect_timeout{5000};  // first FirmwareStatus, wall time
  bool wait_for_announce = true;  // before the first step, wait for fc_sil's FirmwareStatus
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

  std::optional<proto::FirmwareStatus> last_status() const { return status_; }
  transport::Bus& bus() { return *bus_; }
  std::uint64_t frames_sent() const { return frames_sent_; }
  std::uint64_t frames_received() const { return frames_received_; }
  const std::filesystem::path& recording() const { return recording_path_; }

 private:
  void connect();
  void send(const proto::Frame& frame);
  template <typename Msg>
  void publish(const Msg& msg);
  void on_frame(const transport::CanFrame& frame);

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
  std::optional<proto::FirmwareStatus> status_;
  FcResponse last_{};
  uint32_t camera_frames_ = 0;
  proto::TransferIdCounter tid_[6];
  std::uint64_t frames_sent_ = 0, frames_received_ = 0;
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

 private:
  int pid_ = -1;
  int status_ = 0;
};

// `fc_sil` next to the running executable (`/proc/self/exe`), else throws naming where it looked.
std::filesystem::path find_fc_sil_next_to_self();

}  // namespace cfn::bridge
