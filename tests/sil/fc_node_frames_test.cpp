// FcNodeFrames: the firmware node at frame level (what fc_sil and the replay run).
#include "firmware/node/fc_node_frames.hpp"
#include "transport/bus.hpp"
#include "transport/mem_bus.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

namespace cfn::node {
namespace {

using proto::Frame;

// The host's side in miniature: encodes messages into frames with per-subject transfer-IDs.
class HostFrames {
 public:
  template <typename Msg>
  std::vector<Frame> frames(const Msg& msg) {
    std::vector<std::uint8_t> payload(Msg::kPayloadSize);
    const std::size_t size = proto::encode(msg, payload.data(), payload.size());
    auto seg = proto::make_segmenter<Msg>(tid_[Msg::kSubjectId % 64].next(), payload.data(), size);
    std::vector<Frame> out;
    Frame f;
    while (seg.next(f)) out.push_back(f);
    return out;
  }

  // One firmware step's worth of host frames: sensors (optional), then the clock.
  std::vector<Frame> step(std::uint32_t step, bool sensors = true, bool waypoints = true,
                          std::uint8_t tick_inputs = 0) {
    std::vector<Frame> out;
    auto add = [&](const std::vector<Frame>& fs) { out.insert(out.end(), fs.begin(), fs.end()); };
    if (step == 0) {
      proto::ModeCommand m;
      m.arm = true;
      m.waypoint_source = proto::WaypointSource::GroundTruth;
      add(frames(m));
    }
    if (sensors) {
      proto::Imu imu;
      imu.step = step;
      imu.accel_q16 = {0, 0, 9 * 65536 + 52429};  // hovering: +g specific force
      add(frames(imu));
      proto::StateEstimate est;
      est.step = step;
      est.attitude_q16 = {65536, 0, 0, 0};
      add(frames(est));
    }
    if (waypoints && step % 8 == 0) {
      proto::GroundTruthWaypoints wp;
      wp.step = step;
      for (std::size_t i = 0; i < proto::kWaypointCount; ++i)
        wp.points_q16[i] = {static_cast<std::int32_t>((i + 1) * 65536), 0, 0};
      add(frames(wp));
    }
    proto::ClockTick tick;
    tick.step = step;
    tick.time_us = std::uint64_t{step} * 2000U;
    tick.inputs = tick_inputs;
    add(frames(tick));
    return out;
  }

 private:
  proto::TransferIdCounter tid_[64];
};

struct Sent {
  std::vector<Frame> frames;
};

Sent feed(FcNodeFrames& node, const std::vector<Frame>& frames) {
  Sent s;
  for (const Frame& f : frames) {
    const Outbox& out = node.on_frame(f);
    for (std::size_t i = 0; i < out.count; ++i) s.frames.push_back(out.frames[i]);
  }
  return s;
}

std::uint16_t subject_of(const Frame& f) { return static_cast<std::uint16_t>((f.can_id >> 8) & 0x1FFFU); }

class FcNodeFramesTest : public ::testing::Test {
 protected:
  void SetUp() override { node = std::make_unique<FcNodeFrames>(fc::Config{}); }
  std::unique_ptr<FcNodeFrames> node;
  HostFrames host;
};

TEST_F(FcNodeFramesTest, TickAnswersTelemetryStatusAndMotorCommandLast) {
  const Sent s = feed(*node, host.step(0));
  ASSERT_EQ(s.frames.size(), 4U);
  EXPECT_EQ(subject_of(s.frames[0]), proto::PilotTelemetry::kSubjectId);
  EXPECT_EQ(subject_of(s.frames[1]), proto::PilotTelemetry::kSubjectId);
  EXPECT_EQ(subject_of(s.frames[2]), proto::FirmwareStatus::kSubjectId);
  EXPECT_EQ(subject_of(s.frames[3]), proto::MotorCommand::kSubjectId);
  EXPECT_EQ(s.frames[3].can_id & 0x7FU, proto::kFlightControllerNodeId);
  proto::MotorCommand m;
  ASSERT_TRUE(proto::decode(s.frames[3].data.data(), proto::MotorCommand::kPayloadSize, m));
  EXPECT_EQ(m.step_echo, 0U);
  // Step 1: no telemetry (every 5th step), no status (same simulated second): motors only.
  const Sent s1 = feed(*node, host.step(1));
  ASSERT_EQ(s1.frames.size(), 1U);
  ASSERT_TRUE(proto::decode(s1.frames[0].data.data(), proto::MotorCommand::kPayloadSize, m));
  EXPECT_EQ(m.step_echo, 1U);
}

TEST_F(FcNodeFramesTest, FirmwareStatusOncePerSimulatedSecond) {
  int statuses = 0, motors = 0, telemetry_frames = 0;
  for (std::uint32_t k = 0; k < 1500; ++k) {  // 0 .. 2.998 s
    for (const Frame& f : feed(*node, host.step(k)).frames) {
      statuses += subject_of(f) == proto::FirmwareStatus::kSubjectId;
      motors += subject_of(f) == proto::MotorCommand::kSubjectId;
      telemetry_frames += subject_of(f) == proto::PilotTelemetry::kSubjectId;
    }
  }
  EXPECT_EQ(statuses, 3);  // at 0 s, 1 s, 2 s
  EXPECT_EQ(motors, 1500);
  EXPECT_EQ(telemetry_frames, 2 * 300);  // 100 Hz, two frames each
}

TEST_F(FcNodeFramesTest, CameraFrameWithCorruptedByteIsRejectedByCrc) {
  proto::CameraFrame cam;
  cam.frame_index = 7;
  for (std::size_t i = 0; i < cam.pixels.size(); ++i) cam.pixels[i] = static_cast<std::uint8_t>(i * 13);
  std::vector<Frame> good = host.frames(cam);
  ASSERT_EQ(good.size(), 49U);
  feed(*node, good);
  EXPECT_EQ(node->node().last_camera_frame().frame_index, 7U);
  feed(*node, host.step(0, true, true, proto::kTickHasCamera));  // the frame is held: it steps
  EXPECT_TRUE(node->node().camera_fresh());
  EXPECT_EQ(node->node().steps(), 1U);

  cam.frame_index = 8;
  cam.step = 1;
  std::vector<Frame> bad = host.frames(cam);
  bad[20].data[5] ^= 0x10U;
  feed(*node, bad);
  EXPECT_EQ(node->node().last_camera_frame().frame_index, 7U);
  // The tick says a camera frame belongs to step 1, and the node has none: it does not step.
  EXPECT_TRUE(feed(*node, host.step(1, true, true, proto::kTickHasCamera)).frames.empty());
  EXPECT_EQ(node->node().steps(), 1U);
  EXPECT_EQ(node->status().incomplete_steps, 1U);
  EXPECT_EQ(node->rx().crc_error, 1U);
  EXPECT_EQ(node->status().rx_errors, 1U);
}

TEST_F(FcNodeFramesTest, DuplicatedClockFrameStepsOnce) {
  std::vector<Frame> frames = host.step(0);
  frames.push_back(frames.back());  // the ClockTick again
  const Sent s = feed(*node, frames);
  EXPECT_EQ(node->node().steps(), 1U);
  EXPECT_EQ(s.frames.size(), 4U);
  EXPECT_EQ(node->rx().duplicate, 1U);
}

constexpr std::uint8_t kSensors = proto::kTickHasImu | proto::kTickHasEstimate;

TEST_F(FcNodeFramesTest, RepeatedTickGetsTheSameAnswerWithoutSteppingAgain) {
  feed(*node, host.step(0, true, true, kSensors));
  const std::vector<Frame> step1 = host.step(1, true, true, kSensors);
  const Sent first = feed(*node, step1);
  ASSERT_EQ(first.frames.size(), 1U);
  // The host lost the answer and sends step 1 again (new transfers, same contents).
  const Sent again = feed(*node, host.step(1, true, true, kSensors));
  EXPECT_EQ(node->node().steps(), 2U);
  EXPECT_EQ(node->status().repeated_steps, 1U);
  ASSERT_EQ(again.frames.size(), 1U);
  proto::MotorCommand a, b;
  ASSERT_TRUE(proto::decode(first.frames[0].data.data(), proto::MotorCommand::kPayloadSize, a));
  ASSERT_TRUE(proto::decode(again.frames[0].data.data(), proto::MotorCommand::kPayloadSize, b));
  EXPECT_EQ(a.step_echo, b.step_echo);
  EXPECT_EQ(a.motor_q16, b.motor_q16);
  EXPECT_NE(first.frames[0].data[first.frames[0].size - 1U], again.frames[0].data[again.frames[0].size - 1U])
      << "a repeat is a new transfer (new transfer-ID), or the host would drop it as a duplicate";
}

TEST_F(FcNodeFramesTest, StaleTickIsRefusedAndCountedWithoutSteppingBackwards) {
  for (std::uint32_t k = 0; k < 6; ++k) feed(*node, host.step(k, true, true, kSensors));
  // A replayed, older ClockTick: refused, no answer; missed_steps does not wrap.
  EXPECT_TRUE(feed(*node, host.step(2, true, true, kSensors)).frames.empty());
  EXPECT_EQ(node->node().steps(), 6U);
  EXPECT_EQ(node->status().stale_steps, 1U);
  EXPECT_EQ(node->status().missed_steps, 0U);
  EXPECT_EQ(node->node().stale_inputs(), 2U);  // its Imu and StateEstimate were late copies too
  EXPECT_EQ(feed(*node, host.step(6, true, true, kSensors)).frames.size(), 1U);
}

TEST_F(FcNodeFramesTest, TickBeforeItsInputsWaitsForThemThenFliesTheStep) {
  feed(*node, host.step(0, true, true, kSensors));
  std::vector<Frame> frames = host.step(1, true, true, kSensors);  // imu, estimate, tick
  ASSERT_EQ(frames.size(), 3U);
  const Frame tick = frames[2];
  // The tick overtook the estimate: no step, no answer, counted.
  EXPECT_TRUE(feed(*node, {frames[0], tick}).frames.empty());
  EXPECT_EQ(node->status().incomplete_steps, 1U);
  EXPECT_EQ(node->node().steps(), 1U);
  // The estimate arrives, the host asks again: the step is flown once, with both inputs fresh.
  feed(*node, {frames[1]});
  EXPECT_EQ(feed(*node, host.step(1, true, true, kSensors)).frames.size(), 1U);
  EXPECT_EQ(node->node().steps(), 2U);
  EXPECT_EQ(node->status().failsafe_flags, 0U);
}

TEST_F(FcNodeFramesTest, ReorderedSensorFramesStillFlyTheStep) {
  feed(*node, host.step(0));
  std::vector<Frame> frames = host.step(1);  // imu, estimate, tick
  ASSERT_EQ(frames.size(), 3U);
  std::swap(frames[0], frames[1]);
  feed(*node, frames);
  EXPECT_EQ(node->node().steps(), 2U);
  EXPECT_EQ(node->status().rx_errors, 0U);
  EXPECT_EQ(node->status().failsafe_flags, 0U);
}

TEST_F(FcNodeFramesTest, UnknownIdentifierIsIgnoredAndCounted) {
  Frame f;
  f.can_id = proto::make_message_can_id({proto::Priority::Nominal, 999, 1});
  f.size = 2;
  f.data[0] = 0x42;
  f.data[1] = proto::make_tail({true, true, true, 0});
  EXPECT_EQ(node->on_frame(f).count, 0U);
  EXPECT_EQ(node->counters().not_subscribed, 1U);
  EXPECT_EQ(node->status().rx_errors, 1U);
  EXPECT_EQ(node->node().steps(), 0U);
}

TEST_F(FcNodeFramesTest, UndecodableModeCommandCountsAndFlagsInvalidInput) {
  Frame f;
  f.can_id = proto::make_message_can_id({proto::ModeCommand::kPriority, proto::ModeCommand::kSubjectId, 1});
  f.size = 5;
  f.data = {2, 0, 0, 0, proto::make_tail({true, true, true, 0})};  // arm = 2 is out of range
  node->on_frame(f);
  EXPECT_EQ(node->counters().decode_errors, 1U);
  EXPECT_EQ(node->status().decode_errors, 1U);
  EXPECT_NE(node->status().failsafe_flags & proto::kFailsafeInvalidInput, 0U);
}

TEST_F(FcNodeFramesTest, SensorFramesMissingLevelDescendThenDisarm) {
  // Documented limits: fc::Config::stale_limit_us (100 ms) to failsafe, then
  // failsafe_disarm_after_us (12 s) to disarm.
  std::uint32_t k = 0;
  for (; k < 250; ++k) feed(*node, host.step(k));  // 0.5 s armed
  EXPECT_EQ(node->status().mode, proto::FlightMode::Armed);
  const std::uint32_t lost_at = k;
  for (; k < lost_at + 45; ++k) feed(*node, host.step(k, false));  // 88 ms without sensors
  EXPECT_EQ(node->status().mode, proto::FlightMode::Armed);
  for (; k < lost_at + 60; ++k) feed(*node, host.step(k, false));  // past 100 ms
  EXPECT_EQ(node->status().mode, proto::FlightMode::Failsafe);
  EXPECT_NE(node->status().failsafe_flags & proto::kFailsafeEstimateLost, 0U);
  Sent last;
  for (; k < lost_at + 60 + 5950; ++k) last = feed(*node, host.step(k, false));  // +11.9 s
  EXPECT_EQ(node->status().mode, proto::FlightMode::Failsafe);
  for (; k < lost_at + 60 + 6100; ++k) last = feed(*node, host.step(k, false));  // +12.2 s
  EXPECT_EQ(node->status().mode, proto::FlightMode::Disarmed);
  proto::MotorCommand m;
  ASSERT_TRUE(proto::decode(last.frames.back().data.data(), proto::MotorCommand::kPayloadSize, m));
  for (std::int32_t q : m.motor_q16) EXPECT_EQ(q, 0);
}

TEST_F(FcNodeFramesTest, ClockGapLongerThanLimitIsReportedAsClockLost) {
  feed(*node, host.step(0));
  feed(*node, host.step(1));
  EXPECT_EQ(node->status().failsafe_flags & proto::kFailsafeClockLost, 0U);
  feed(*node, host.step(1 + 51));  // 102 ms later: past kClockLossLimitUs
  EXPECT_NE(node->status().failsafe_flags & proto::kFailsafeClockLost, 0U);
  EXPECT_EQ(node->status().missed_steps, 50U);
}

// Seeded faults on the mem bus: whatever arrives, the node neither crashes nor steps more often
// than ticks were sent, drops are counted, and the same seed gives the same counters.
FrameCounters fly_through_faults(std::uint64_t seed) {
  const std::string name = "frames-faults-" + std::to_string(seed);
  transport::FaultConfig faults;
  faults.seed = seed;
  faults.drop = 0.02;
  faults.duplicate = 0.03;
  faults.reorder = 0.03;
  faults.delay = 0.01;
  faults.flip = 0.01;
  transport::MemBus tx(transport::MemHub::named(name), name, faults);
  transport::MemBus rx(transport::MemHub::named(name), name);
  auto node = std::make_unique<FcNodeFrames>(fc::Config{});
  HostFrames host;
  proto::CameraFrame cam;
  for (std::uint32_t k = 0; k < 600; ++k) {
    std::vector<Frame> frames;
    if (k % 8 == 0) {
      cam.frame_index = k / 8;
      frames = host.frames(cam);
    }
    const std::vector<Frame> step = host.step(k);
    frames.insert(frames.end(), step.begin(), step.end());
    for (const Frame& f : frames) tx.send(transport::from_protocol(f));
    if (k == 599) tx.flush_held();
    while (auto f = rx.receive(std::chrono::microseconds(0))) node->on_frame(transport::to_protocol(*f));
  }
  EXPECT_GT(node->node().steps(), 500U);
  EXPECT_LE(node->node().steps(), 600U);
  return node->counters();
}

TEST(FcNodeFramesFaults, SeededMemBusFaultsAreCountedNotFatalAndRepeatable) {
  const FrameCounters a = fly_through_faults(7);
  EXPECT_GT(a.rx_errors, 0U);
  const FrameCounters b = fly_through_faults(7);
  EXPECT_EQ(a.rx_errors, b.rx_errors);
  EXPECT_EQ(a.transfers, b.transfers);
  EXPECT_EQ(a.decode_errors, b.decode_errors);
}

}  // namespace
}  // namespace cfn::node
