// run_sil, fc_sil's loop, on the mem bus: it announces itself while idle, its wall-time
// watchdogs end it with the reason, and a new run after a quiet spell starts from boot.
#include "firmware/node/fc_node_frames.hpp"
#include "firmware/platform/posix/sil_loop.hpp"
#include "transport/bus.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

namespace cfn::sil {
namespace {

using namespace std::chrono_literals;

std::vector<transport::CanFrame> step_frames(std::uint32_t step, proto::TransferIdCounter& tid) {
  proto::ClockTick tick;
  tick.step = step;
  tick.time_us = std::uint64_t{step} * 2000U;
  std::array<std::uint8_t, proto::ClockTick::kPayloadSize> payload{};
  proto::encode(tick, payload.data(), payload.size());
  auto seg = proto::make_segmenter<proto::ClockTick>(tid.next(), payload.data(), payload.size());
  std::vector<transport::CanFrame> out;
  proto::Frame f;
  while (seg.next(f)) out.push_back(transport::from_protocol(f));
  return out;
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

TEST(SilLoop, ARunAfterAQuietSpellStartsFromBoot) {
  auto host = transport::open_bus("mem:sil-loop-reset");
  auto fw = transport::open_bus("mem:sil-loop-reset");
  SilOptions o;
  o.exit_after_idle = 1500ms;
  SilResult r;
  std::thread t([&] { r = run_sil(*fw, o); });
  std::this_thread::sleep_for(50ms);
  proto::TransferIdCounter tid_a, tid_b;
  for (const auto& f : step_frames(0, tid_a)) host->send(f);
  std::this_thread::sleep_for(800ms);  // past kAnnounceAfterIdle: the node is rebuilt
  for (const auto& f : step_frames(0, tid_b)) host->send(f);
  t.join();
  EXPECT_EQ(r.resets, 2U);  // after each run (the second one's before the idle exit)
  EXPECT_EQ(r.steps, 2U);
  // Both runs' step-0 heartbeats carry transfer-ID 0: the second node booted fresh.
  std::vector<std::uint8_t> heartbeat_tids;
  while (auto f = host->receive(0us))
    if (subject_of(*f) == proto::FirmwareStatus::kSubjectId && tail_tid(*f) != node::kAnnounceTransferId)
      heartbeat_tids.push_back(tail_tid(*f));
  EXPECT_EQ(heartbeat_tids, (std::vector<std::uint8_t>{0, 0}));
}

}  // namespace
}  // namespace cfn::sil
