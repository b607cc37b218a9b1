// run_sil, fc_sil's loop, on the mem bus: it announces itself while idle, its wall-time
// watchdogs end it with the reason, a paused host finds the same node, and the host's end of
// run ends the loop at once.
#include "firmware/node/fc_node_frames.hpp"
#include "firmware/platform/posix/sil_loop.hpp"
#include "transport/bus.hpp"
#include "transport/candump.hpp"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <sstream>
#include <thread>
#include <vector>

namespace cfn::sil {
namespace {

using namespace std::chrono_literals;

// The frames of one transfer of `msg`, as the host sends them.
template <typename Msg>
std::vector<transport::CanFrame> frames_of(const Msg& msg, proto::TransferIdCounter& tid) {
  std::array<std::uint8_t, Msg::kPayloadSize> payload{};
  proto::encode(msg, payload.data(), payload.size());
  auto seg = proto::make_segmenter<Msg>(tid.next(), payload.data(), payload.size());
  std::vector<transport::CanFrame> out;
  proto::Frame f;
  while (seg.next(f)) out.push_back(transport::from_protocol(f));
  return out;
}

std::vector<transport::CanFrame> step_frames(std::uint32_t step, proto::TransferIdCounter& tid) {
  proto::ClockTick tick;
  tick.step = step;
  tick.time_us = std::uint64_t{step} * 2000U;
  return frames_of(tick, tid);
}

std::vector<transport::CanFrame> end_of_run_frames(proto::TransferIdCounter& tid) {
  proto::ModeCommand end;
  end.end_of_run = true;
  return frames_of(end, tid);
}

std::uint16_t subject_of(const transport::CanFrame& f) { return static_cast<std::uint16_t>((f.id >> 8) & 0x1FFFU); }
std::uint8_t tail_tid(const transport::CanFrame& f) { return f.data[f.len - 1U] & 0x1FU; }

TEST(SilLoop, IdleFirmwareAnnouncesItselfThenExitsAfterTheIdleLimit) {
  auto host = transport::open_bus("mem:sil-loop-idle");
  auto fw = transport::open_bus("mem:sil-loop-idle");
  SilOptions o;
  o.exit_after_idle = 700ms;
  const auto start = std::chrono::steady_clock::now();
  const SilResult r = run_sil(*fw, o);
  EXPECT_LT(std::chrono::steady_clock::now() - start, 3s);
  EXPECT_EQ(r.reason, "no frame for 700 ms");
  int announces = 0;
  while (auto f = host->receive(0us)) {
    EXPECT_EQ(subject_of(*f), proto::FirmwareStatus::kSubjectId);
    EXPECT_EQ(tail_tid(*f), node::kAnnounceTransferId);
    ++announces;
  }
  EXPECT_EQ(announces, 2);  // at boot and 500 ms later
}

TEST(SilLoop, HostThatGoesAwayAfterTheFirstTickEndsTheLoop) {
  auto host = transport::open_bus("mem:sil-loop-away");
  auto fw = transport::open_bus("mem:sil-loop-away");
  SilOptions o;
  o.host_timeout = 300ms;
  SilResult r;
  std::thread t([&] { r = run_sil(*fw, o); });
  std::this_thread::sleep_for(50ms);
  proto::TransferIdCounter tid;
  for (const auto& f : step_frames(0, tid)) host->send(f);
  t.join();
  EXPECT_EQ(r.reason, "host went away: no ClockTick for 300 ms");
  EXPECT_EQ(r.steps, 1U);
}

TEST(SilLoop, APausedHostFindsTheFirmwareWhereItLeftIt) {
  // A host stalled past any announce period (here 800 ms; a SIGSTOP, a debugger) must not
  // find a rebooted, disarmed firmware: the same node goes on, and no announce is sent into
  // the run.
  auto host = transport::open_bus("mem:sil-loop-pause");
  auto fw = transport::open_bus("mem:sil-loop-pause");
  SilOptions o;
  o.exit_after_idle = 1500ms;
  SilResult r;
  std::thread t([&] { r = run_sil(*fw, o); });
  std::this_thread::sleep_for(50ms);
  proto::TransferIdCounter tid;
  for (const auto& f : step_frames(0, tid)) host->send(f);
  std::this_thread::sleep_for(800ms);
  for (const auto& f : step_frames(1, tid)) host->send(f);
  t.join();
  EXPECT_EQ(r.steps, 2U);
  std::vector<std::uint8_t> status_tids, motor_tids;
  while (auto f = host->receive(0us)) {
    if (subject_of(*f) == proto::FirmwareStatus::kSubjectId) status_tids.push_back(tail_tid(*f));
    if (subject_of(*f) == proto::MotorCommand::kSubjectId) motor_tids.push_back(tail_tid(*f));
  }
  // The boot announce (31), then the heartbeat of step 0 only: no announce after the first step.
  EXPECT_EQ(status_tids, (std::vector<std::uint8_t>{node::kAnnounceTransferId, 0}));
  EXPECT_EQ(motor_tids, (std::vector<std::uint8_t>{0, 1}));  // one node: its counter went on
}

TEST(SilLoop, TheHostEndingTheRunEndsTheLoopAtOnce) {
  auto host = transport::open_bus("mem:sil-loop-end");
  auto fw = transport::open_bus("mem:sil-loop-end");
  SilOptions o;
  o.exit_after_idle = 5000ms;
  SilResult r;
  const auto start = std::chrono::steady_clock::now();
  std::thread t([&] { r = run_sil(*fw, o); });
  std::this_thread::sleep_for(50ms);
  proto::TransferIdCounter tid, mode_tid;
  for (const auto& f : step_frames(0, tid)) host->send(f);
  for (const auto& f : end_of_run_frames(mode_tid)) host->send(f);
  t.join();
  EXPECT_EQ(r.reason, "the host ended the run");
  EXPECT_LT(std::chrono::steady_clock::now() - start, 1s);
}

// The firmware end's recording is the bus as it crossed there, in order: each step's frames as
// they arrived, then the answer; a frame no answer follows (a stranger's, here a classic
// frame, and the end of run) is written too. A listener on the same bus sees the same
// sequence (the lockstep: nothing is sent while the other side works). Stamps never go back.
TEST(SilLoop, TheRecordingListsTheFramesInTheOrderTheyCrossedTheBus) {
  auto host = transport::open_bus("mem:sil-loop-record");
  auto fw = transport::open_bus("mem:sil-loop-record");
  std::ostringstream recording;
  SilOptions o;
  o.exit_after_idle = 5000ms;
  o.record = &recording;
  SilResult r;
  std::thread t([&] { r = run_sil(*fw, o); });
  // The boot announce, outside the run (the listener joins after it).
  for (auto until = std::chrono::steady_clock::now() + 2s; std::chrono::steady_clock::now() < until;)
    if (host->receive(10ms)) break;
  auto listener = transport::open_bus("mem:sil-loop-record");
  proto::TransferIdCounter tid, mode_tid;
  transport::CanFrame stranger;
  stranger.extended = false;
  stranger.fd = false;
  stranger.brs = false;
  stranger.id = 0x123;
  stranger.len = 2;
  for (std::uint32_t step = 0; step < 5; ++step) {
    if (step == 2) host->send(stranger);  // not Cyphal: no answer, still recorded
    for (const auto& f : step_frames(step, tid)) host->send(f);
    bool answered = false;  // the MotorCommand is the last frame of the step's answer
    for (auto until = std::chrono::steady_clock::now() + 2s; !answered && std::chrono::steady_clock::now() < until;) {
      const auto f = host->receive(10ms);
      answered = f && subject_of(*f) == proto::MotorCommand::kSubjectId;
    }
    ASSERT_TRUE(answered) << "step " << step;
  }
  host->send(stranger);  // the last frames get no answer
  const std::vector<transport::CanFrame> end = end_of_run_frames(mode_tid);
  for (const auto& f : end) host->send(f);
  t.join();
  EXPECT_EQ(r.reason, "the host ended the run");
  EXPECT_EQ(r.steps, 5U);

  std::vector<transport::CanFrame> crossed;
  while (auto f = listener->receive(0us)) crossed.push_back(*f);
  std::istringstream in(recording.str());
  transport::CandumpReader reader(in, "firmware-end");
  std::vector<transport::CanFrame> recorded;
  std::uint64_t last_stamp = 0;
  while (auto rec = reader.next()) {
    EXPECT_GE(rec->timestamp_us, last_stamp) << "line " << reader.line_number();
    last_stamp = rec->timestamp_us;
    recorded.push_back(rec->frame);
  }
  ASSERT_EQ(recorded.size(), crossed.size());
  for (std::size_t i = 0; i < crossed.size(); ++i) EXPECT_EQ(recorded[i], crossed[i]) << "frame " << i;
  EXPECT_EQ(recorded.back(), end.back()) << "the end of run is the last line";
}

}  // namespace
}  // namespace cfn::sil
