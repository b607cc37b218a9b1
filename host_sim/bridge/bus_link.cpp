#include "host_sim/bridge/bus_link.hpp"

#include "host_sim/bridge/sim_messages.hpp"

#include <algorithm>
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


void BusLink::begin_run(const std::filesystem::path& flight_log) {
  if (!options_.record_host_end) return;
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
  outgoing_.push_back(transport::from_protocol(frame));
  ++frames_sent_;
}

void BusLink::flush() {
  // One system call for a step's frames on the udp bus (a camera frame alone is 49 frames).
  // The queue is emptied even when the bus throws; it keeps its capacity (no allocation per
  // step).
  struct Empty {
    std::vector<transport::CanFrame>& queue;
    ~Empty() { queue.clear(); }
  } empty{outgoing_};
  bus_->send_batch(outgoing_.data(), outgoing_.size());
  // The steps before this one go to disk now, while the firmware works on this one: a flush
  // after the answer put a system call on the lockstep's path. So between two steps the file
  // holds every whole step but the latest; every way out of the link (end_run, a timeout, the
  // peer's exit, the destructor) flushes the rest.
  if (recording_file_.is_open()) recording_file_.flush();
  // Recorded once sent, while the firmware works on them: formatting the lines before the
  // send put them on the lockstep's path. The file's order and stamps are the same (nothing
  // is received in between, and stamp_us_ moves only after the step's send).
  if (recorder_)
    for (const transport::CanFrame& f : outgoing_) recorder_->write(stamp_us_, f);
}

template <typename Msg>
void BusLink::publish(const Msg& msg) {
  std::array<std::uint8_t, Msg::kPayloadSize> payload{};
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
      if (proto::decode(t.payload, t.payload_size, m)) telemetry_ = m;  // used once complete
      break;
    }
    case proto::FirmwareStatus::kSubjectId: {
      proto::FirmwareStatus m;
      if (proto::decode(t.payload, t.payload_size, m)) step_status_ = m;
      break;
    }
    default: break;
  }
}

void BusLink::publish_step(const HostMessages& m, bool with_mode) {
  if (with_mode) publish(m.mode);
  if (m.imu) publish(*m.imu);  // absent when a fault is injected (FaultInjectingLink)
  if (m.estimate) publish(*m.estimate);
  if (m.waypoints) publish(*m.waypoints);
  if (m.camera) publish(*m.camera);
  publish(m.clock);
  flush();
}

bool BusLink::answer_complete(std::uint32_t step, std::uint64_t time_us) const {
  if (!motors_ || motors_->step_echo != step) return false;
  if ((motors_->parts & proto::kAnswerHasTelemetry) != 0U && (!telemetry_ || telemetry_->step != step))
    return false;
  if ((motors_->parts & proto::kAnswerHasStatus) != 0U &&
      (!step_status_ || step_status_->uptime_us != time_us))
    return false;
  return true;
}

void BusLink::check_peer() {
  if (!options_.peer_exited) return;
  if (const auto how = options_.peer_exited()) {
    if (recording_file_.is_open()) recording_file_.flush();
    throw FcExited(*how + " while the host waited for step " + std::to_string(lockstep_.steps));
  }
}

const proto::RxCounters& BusLink::rx() const { return rx_->reassembler.counters(); }

FcResponse BusLink::step(const FcRequest& request) {
  if (!connected_) connect();
  HostMessages m = messages_of(request, camera_frames_);
  const bool mode_changed = !last_mode_ || last_mode_->arm != m.mode.arm ||
                            last_mode_->pilot != m.mode.pilot ||
                            last_mode_->waypoint_source != m.mode.waypoint_source;
  if (mode_changed) m.clock.inputs = static_cast<std::uint8_t>(m.clock.inputs | proto::kTickHasMode);
  motors_.reset();
  telemetry_.reset();
  step_status_.reset();
  publish_step(m, mode_changed);
  if (mode_changed) last_mode_ = m.mode;
  if (m.camera) ++camera_frames_;
  stamp_us_ = m.clock.time_us;  // frames after the tick carry its time, as the recorder does

  // Poll in short slices so a dead child is noticed at once; re-send on a doubling interval.
  constexpr std::chrono::milliseconds kPeerPoll{20};
  const auto give_up = Clock::now() + options_.answer_timeout;
  auto interval = options_.retry_after;
  auto next_retry = Clock::now() + interval;
  // The child is looked at before the wait and then once per poll slice (20 ms), however many
  // frames arrive meanwhile, not once per frame: waitpid is a system call.
  check_peer();
  auto next_peer_check = Clock::now() + kPeerPoll;
  for (;;) {
    const auto now = Clock::now();
    if (now >= next_peer_check) {
      check_peer();
      next_peer_check = now + kPeerPoll;
    }
    if (now >= give_up) break;
    if (now >= next_retry) {
      ++lockstep_.retries;
      publish_step(m, mode_changed);
      interval = std::min(interval * 2, options_.retry_max);
      next_retry = now + interval;
      continue;
    }
    const auto until = std::min({next_retry, give_up, now + kPeerPoll});
    const auto f = bus_->receive(std::max(std::chrono::duration_cast<std::chrono::microseconds>(until - now),
                                          std::chrono::microseconds(1)));
    if (!f) continue;
    on_frame(*f);
    if (motors_ && motors_->step_echo != request.step) {
      ++lockstep_.stale_answers;  // a late copy of an earlier answer
      motors_.reset();
      continue;
    }
    if (answer_complete(request.step, m.clock.time_us)) {
      apply(*motors_, last_);
      if (telemetry_ && (motors_->parts & proto::kAnswerHasTelemetry) != 0U) apply(*telemetry_, last_);
      // The core's flags come with the telemetry (PilotTelemetry::core_flags), as in process.
      if (step_status_ && (motors_->parts & proto::kAnswerHasStatus) != 0U) status_ = step_status_;
      ++lockstep_.steps;
      return last_;
    }
  }
  if (recording_file_.is_open()) recording_file_.flush();
  throw FcTimeout("fc_sil did not answer step " + std::to_string(request.step) + " within " +
                  std::to_string(options_.answer_timeout.count()) + " ms (" +
                  std::to_string(lockstep_.retries) + " re-sends so far)");
}

void BusLink::end_run() {
  if (ended_ || !connected_) return;
  ended_ = true;
  proto::ModeCommand end;
  end.end_of_run = true;
  // Sent a few times: nothing answers it, and fc_sil's exit must not hang on one lost frame.
  for (int i = 0; i < 3; ++i) publish(end);
  flush();
  if (recording_file_.is_open()) recording_file_.flush();
}

BusLink::~BusLink() {
  try {
    end_run();
  } catch (...) {  // a destructor must not throw; the bus may already be gone
  }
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
  const std::string exe = args[0];
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), environ);
  if (rc != 0) throw std::runtime_error(exe + ": cannot start fc_sil (error " + std::to_string(rc) + ")");
  pid_ = pid;
}

FcSilProcess::~FcSilProcess() { stop(); }

std::optional<std::string> FcSilProcess::exited() {
  if (how_) return how_;
  if (pid_ <= 0) return std::nullopt;
  int st = 0;
  if (::waitpid(pid_, &st, WNOHANG) != pid_) return std::nullopt;
  pid_ = -1;
  status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  how_ = WIFEXITED(st) ? "fc_sil exited with status " + std::to_string(WEXITSTATUS(st))
                       : "fc_sil was killed by signal " + std::to_string(WTERMSIG(st));
  return how_;
}

int FcSilProcess::stop() {
  if (pid_ <= 0) return status_;
  int st = 0;
  // A child told that the run is over (BusLink::end_run) exits by itself: give it a moment.
  for (int i = 0; i < 30; ++i) {
    if (exited()) return status_;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid_, SIGTERM);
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
