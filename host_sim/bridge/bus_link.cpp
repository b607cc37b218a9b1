#include "host_sim/bridge/bus_link.hpp"

#include "host_sim/bridge/sim_messages.hpp"

#include <array>
#include <thread>
#include <vector>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace cfn::bridge {
namespace {
using Clock = std::chrono::steady_clock;

template <typename Msg>
constexpr std::size_t tid_slot() {
  if constexpr (Msg::kSubjectId == proto::ClockTick::kSubjectId) return 0;
  else if constexpr (Msg::kSubjectId == proto::Imu::kSubjectId) return 1;
  else if constexpr (Msg::kSubjectId == proto::StateEstimate::kSubjectId) return 2;
  else if constexpr (Msg::kSubjectId == proto::GroundTruthWaypoints::kSubjectId) return 3;
  else if constexpr (Msg::kSubjectId == proto::CameraFrame::kSubjectId) return 4;
  else return 5;
}

template <typename Msg>
proto::Subscription subscription_of() {
  return {Msg::kSubjectId, static_cast<std::uint16_t>(Msg::kPayloadSize), 1000000};
}

}  // namespace

struct BusLink::Rx {
  proto::Reassembler<3, 3, proto::PilotTelemetry::kPayloadSize> reassembler;
};

BusLink::BusLink(std::unique_ptr<transport::Bus> bus, BusLinkOptions options)
    : bus_(std::move(bus)), options_(options), rx_(std::make_unique<Rx>()) {
  if (!bus_) throw std::invalid_argument("BusLink: no bus");
  rx_->reassembler.subscribe(subscription_of<proto::MotorCommand>());
  rx_->reassembler.subscribe(subscription_of<proto::PilotTelemetry>());
  rx_->reassembler.subscribe(subscription_of<proto::FirmwareStatus>());
  connected_ = !options_.wait_for_announce;
}

BusLink::~BusLink() = default;

void BusLink::begin_run(const std::filesystem::path& flight_log) {
  std::filesystem::path p = flight_log;
  p.replace_extension(".candump.log");
  record_to(p);
}

void BusLink::record_to(const std::filesystem::path& path) {
  recorder_.reset();
  recording_file_ = std::ofstream(path, std::ios::trunc);
  if (!recording_file_) throw transport::TransportError(path.string() + ": cannot open the candump recording for writing");
  recording_path_ = path;
  recorder_ = std::make_unique<transport::CandumpWriter>(recording_file_);
}

void BusLink::connect() {
  // fc_sil says FirmwareStatus while it is idle; until then frames would be lost (a udp
  // listener that has not joined the group yet). Nothing heard here is recorded.
  const auto deadline = Clock::now() + options_.connect_timeout;
  while (Clock::now() < deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now());
    const auto f = bus_->receive(std::max(left, std::chrono::microseconds(1)));
    if (!f) continue;
    proto::Frame pf;
    try {
      pf = transport::to_protocol(*f);
    } catch (const transport::TransportError&) {
      continue;
    }
    proto::Transfer t;
    if (rx_->reassembler.accept(pf, 0, t) == proto::RxResult::TransferComplete &&
        t.id.subject_id == proto::FirmwareStatus::kSubjectId) {
      connected_ = true;
      // Start the run's reassembly from scratch: the announce's transfer-ID must not make the
      // first in-run heartbeat look like a duplicate.
      rx_ = std::make_unique<Rx>();
      rx_->reassembler.subscribe(subscription_of<proto::MotorCommand>());
      rx_->reassembler.subscribe(subscription_of<proto::PilotTelemetry>());
      rx_->reassembler.subscribe(subscription_of<proto::FirmwareStatus>());
      return;
    }
  }
  throw FcTimeout("fc_sil did not announce itself on " + bus_->spec() + " within " +
                  std::to_string(options_.connect_timeout.count()) + " ms");
}

void BusLink::send(const proto::Frame& frame) {
  const transport::CanFrame f = transport::from_protocol(frame);
  bus_->send(f);
  ++frames_sent_;
  if (recorder_) recorder_->write(stamp_us_, f);
}

template <typename Msg>
void BusLink::publish(const Msg& msg) {
  std::vector<std::uint8_t> payload(Msg::kPayloadSize);
  const std::size_t size = proto::encode(msg, payload.data(), payload.size());
  proto::TransferSegmenter seg =
      proto::make_segmenter<Msg>(tid_[tid_slot<Msg>()].next(), payload.data(), size);
  proto::Frame f;
  while (seg.next(f)) send(f);
}

void BusLink::on_frame(const transport::CanFrame& frame) {
  ++frames_received_;
  if (recorder_) recorder_->write(stamp_us_, frame);
  proto::Frame pf;
  try {
    pf = transport::to_protocol(frame);
  } catch (const transport::TransportError&) {
    return;
  }
  proto::Transfer t;
  if (rx_->reassembler.accept(pf, stamp_us_, t) != proto::RxResult::TransferComplete) return;
  switch (t.id.subject_id) {
    case proto::MotorCommand::kSubjectId: {
      proto::MotorCommand m;
      if (proto::decode(t.payload, t.payload_size, m)) motors_ = m;
      break;
    }
    case proto::PilotTelemetry::kSubjectId: {
      proto::PilotTelemetry m;
      if (proto::decode(t.payload, t.payload_size, m)) apply(m, last_);
      break;
    }
    case proto::FirmwareStatus::kSubjectId: {
      proto::FirmwareStatus m;
      if (proto::decode(t.payload, t.payload_size, m)) {
        status_ = m;
        last_.failsafe_flags = m.failsafe_flags;
      }
      break;
    }
    default: break;
  }
}

FcResponse BusLink::step(const FcRequest& request) {
  if (!connected_) connect();
  const HostMessages m = messages_of(request, camera_frames_);
  const bool mode_changed = !last_mode_ || last_mode_->arm != m.mode.arm ||
                            last_mode_->pilot != m.mode.pilot ||
                            last_mode_->waypoint_source != m.mode.waypoint_source;
  if (mode_changed) {
    publish(m.mode);
    last_mode_ = m.mode;
  }
  publish(m.imu);
  publish(m.estimate);
  if (m.waypoints) publish(*m.waypoints);
  if (m.camera) {
    publish(*m.camera);
    ++camera_frames_;
  }
  publish(m.clock);
  stamp_us_ = m.clock.time_us;  // frames after the tick carry its time, as the recorder does

  motors_.reset();
  const auto deadline = Clock::now() + options_.answer_timeout;
  for (;;) {
    const auto now = Clock::now();
    if (now >= deadline) break;
    const auto f = bus_->receive(std::chrono::duration_cast<std::chrono::microseconds>(deadline - now));
    if (!f) break;
    on_frame(*f);
    if (motors_ && motors_->step_echo == request.step) {
      apply(*motors_, last_);
      // Whole steps on disk: a reader (replay, a test) sees the run even while the link lives.
      if (recording_file_.is_open()) recording_file_.flush();
      return last_;
    }
  }
  if (recording_file_.is_open()) recording_file_.flush();
  throw FcTimeout("fc_sil did not answer step " + std::to_string(request.step) + " within " +
                  std::to_string(options_.answer_timeout.count()) + " ms");
}

FcSilProcess::FcSilProcess(const std::filesystem::path& executable, const std::string& bus_spec,
                           const std::vector<std::string>& extra_args) {
  if (!std::filesystem::exists(executable))
    throw std::runtime_error(executable.string() + ": fc_sil executable not found");
  std::vector<std::string> args{executable.string(), "--can", bus_spec};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string exe = args.front();
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), environ);
  if (rc != 0) throw std::runtime_error(exe + ": cannot start fc_sil (error " + std::to_string(rc) + ")");
  pid_ = pid;
}

FcSilProcess::~FcSilProcess() { stop(); }

int FcSilProcess::stop() {
  if (pid_ <= 0) return status_;
  ::kill(pid_, SIGTERM);
  int st = 0;
  for (int i = 0; i < 200; ++i) {  // 2 s for a clean exit
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      pid_ = -1;
      status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      return status_;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, &st, 0);
  pid_ = -1;
  status_ = 128 + SIGKILL;
  return status_;
}

std::filesystem::path find_fc_sil_next_to_self() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path candidate = self.parent_path() / "fc_sil";
  if (ec || !std::filesystem::exists(candidate))
    throw std::runtime_error("fc_sil not found next to " + self.string() + " (looked for " +
                             candidate.string() + "); build target fc_sil or pass --fc-sil PATH");
  return candidate;
}

}  // namespace cfn::bridge
