// Message codecs (round trip, exact sizes, enum ranges, byte layout), the catalog table and the
// CAN FD bus-load budget.
#include "shared/protocol/bus_load.hpp"
#include "shared/protocol/messages.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

namespace {

using namespace cfn::proto;

constexpr std::int32_t kOneQ16 = 65536;

std::array<std::uint8_t, kMaxPayloadSize + 8> g_buffer{};  // camera-sized; too big for the stack on the M7

// Encodes, checks the size, decodes into a fresh struct and re-encodes: equal bytes mean every
// field survived. Also checks that one byte less or more is rejected.
template <typename Msg>
void expect_round_trip(const Msg& msg) {
  const std::size_t n = encode(msg, g_buffer.data(), g_buffer.size());
  ASSERT_EQ(n, Msg::kPayloadSize) << Msg::kName;
  static Msg decoded;
  decoded = Msg{};
  ASSERT_TRUE(decode(g_buffer.data(), n, decoded)) << Msg::kName;
  static std::array<std::uint8_t, kMaxPayloadSize + 8> again{};
  ASSERT_EQ(encode(decoded, again.data(), again.size()), n);
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(static_cast<int>(again[i]), static_cast<int>(g_buffer[i])) << Msg::kName << " byte " << static_cast<int>(i);
  }
  EXPECT_FALSE(decode(g_buffer.data(), n - 1U, decoded)) << Msg::kName << " one byte short";
  EXPECT_FALSE(decode(g_buffer.data(), n + 1U, decoded)) << Msg::kName << " one byte long";
  EXPECT_FALSE(decode(nullptr, n, decoded)) << Msg::kName << " null";
  EXPECT_EQ(encode(msg, g_buffer.data(), n - 1U), 0U) << Msg::kName << " buffer too small";
}

TEST(MessageCodec, ClockTickRoundTripsAndRejectsWrongSizes) {
  ClockTick m;
  m.step = 0xDEADBEEFU;
  m.time_us = 0x0123456789ABCDEFULL;
  expect_round_trip(m);
  ClockTick d;
  ASSERT_TRUE(decode(g_buffer.data(), ClockTick::kPayloadSize, d));
  EXPECT_EQ(d.step, m.step);
  EXPECT_EQ(d.time_us, m.time_us);
}

TEST(MessageCodec, ImuIsLittleEndianTwosComplementQ16) {
  Imu m;
  m.step = 2;
  m.gyro_q16 = {-kOneQ16, kOneQ16 / 2, 1};  // -1.0, 0.5, 2^-16 rad/s
  m.accel_q16 = {0, 0, 9 * kOneQ16 + 52429};  // ~9.8 m/s^2 up
  expect_round_trip(m);
  // gyro x = -65536 = 0xFFFF0000 -> bytes 00 00 FF FF at offset 4 (after the step).
  EXPECT_EQ(static_cast<int>(g_buffer[4]), 0x00);
  EXPECT_EQ(static_cast<int>(g_buffer[6]), 0xFF);
  EXPECT_EQ(static_cast<int>(g_buffer[7]), 0xFF);
  // gyro y = 32768 = 0x00008000 -> 00 80 00 00 at offset 8
  EXPECT_EQ(static_cast<int>(g_buffer[9]), 0x80);
  Imu d;
  ASSERT_TRUE(decode(g_buffer.data(), Imu::kPayloadSize, d));
  EXPECT_EQ(d.gyro_q16[0], -kOneQ16);
  EXPECT_EQ(d.accel_q16[2], 9 * kOneQ16 + 52429);
}

TEST(MessageCodec, StateEstimateRoundTrips) {
  StateEstimate m;
  m.step = 77;
  m.attitude_q16 = {kOneQ16, -3, 4, -5};
  m.velocity_body_q16 = {12 * kOneQ16, -kOneQ16, 0x7FFFFFFF};
  expect_round_trip(m);
}

TEST(MessageCodec, GroundTruthWaypointsRoundTrip) {
  GroundTruthWaypoints m;
  m.step = 9;
  for (std::size_t i = 0; i < kWaypointCount; ++i) {
    m.points_q16[i] = {static_cast<std::int32_t>(i) * kOneQ16, -static_cast<std::int32_t>(i), INT32_MIN};
  }
  expect_round_trip(m);
}

TEST(MessageCodec, CameraFrameCarriesAll3072PixelsInRowMajorOrder) {
  static CameraFrame m;
  m.step = 1234;
  m.frame_index = 56;
  for (std::size_t i = 0; i < kCameraPixels; ++i) m.pixels[i] = static_cast<std::uint8_t>(i * 31U);
  expect_round_trip(m);
  EXPECT_EQ(static_cast<int>(g_buffer[8 + 65]), static_cast<int>(static_cast<std::uint8_t>(65U * 31U)));  // row 1, col 1
}

TEST(MessageCodec, MotorCommandEchoesTheStep) {
  MotorCommand m;
  m.step_echo = 4242;
  m.motor_q16 = {0, kOneQ16, kOneQ16 / 4, kOneQ16 / 3};
  expect_round_trip(m);
  MotorCommand d;
  ASSERT_TRUE(decode(g_buffer.data(), MotorCommand::kPayloadSize, d));
  EXPECT_EQ(d.step_echo, 4242U);
}

TEST(MessageCodec, PilotTelemetryRoundTripsAndRejectsUnknownEnums) {
  PilotTelemetry m;
  m.step = 5;
  m.mode = FlightMode::Armed;
  m.pilot = PilotKind::Cfn;
  m.waypoint_source = WaypointSource::GroundTruth;
  m.taer_q16 = {kOneQ16 / 2, -kOneQ16, kOneQ16, 7};
  m.predicted_waypoints_q16[4] = {1, 2, 3};
  expect_round_trip(m);
  PilotTelemetry d;
  ASSERT_TRUE(decode(g_buffer.data(), PilotTelemetry::kPayloadSize, d));
  EXPECT_EQ(static_cast<int>(d.pilot), static_cast<int>(PilotKind::Cfn));
  g_buffer[4] = 3;  // mode: only 0..2 exist
  EXPECT_FALSE(decode(g_buffer.data(), PilotTelemetry::kPayloadSize, d));
  g_buffer[4] = 1;
  g_buffer[5] = 3;  // pilot: only 0..2 exist
  EXPECT_FALSE(decode(g_buffer.data(), PilotTelemetry::kPayloadSize, d));
}

TEST(MessageCodec, FirmwareStatusRoundTrips) {
  FirmwareStatus m;
  m.uptime_us = 3'600'000'000ULL;
  m.mode = FlightMode::Failsafe;
  m.pilot = PilotKind::Pid2;
  m.failsafe_flags = kFailsafeClockLost | kFailsafeInvalidInput;
  m.rx_errors = 11;
  m.decode_errors = 12;
  m.missed_steps = 13;
  expect_round_trip(m);
}

TEST(MessageCodec, ModeCommandRejectsAnAmbiguousArmByte) {
  ModeCommand m;
  m.arm = true;
  m.pilot = PilotKind::Pid2;
  m.waypoint_source = WaypointSource::GroundTruth;
  expect_round_trip(m);
  EXPECT_EQ(static_cast<int>(g_buffer[0]), 1);
  ModeCommand d;
  g_buffer[0] = 2;
  EXPECT_FALSE(decode(g_buffer.data(), ModeCommand::kPayloadSize, d));
  g_buffer[0] = 0;
  g_buffer[2] = 2;  // waypoint source: only 0..1 exist
  EXPECT_FALSE(decode(g_buffer.data(), ModeCommand::kPayloadSize, d));
}

// Counts the fields a printer hook reports.
class CountingSink : public FieldSink {
 public:
  void integer(const char*, std::int64_t) override { ++fields; }
  void q16(const char*, std::int32_t) override { ++fields; }
  void bytes(const char*, const std::uint8_t*, std::size_t n) override { ++fields; byte_count += n; }
  int fields = 0;
  std::size_t byte_count = 0;
};

TEST(Catalog, ListsEveryMessageWithItsSizeRateAndPrinter) {
  EXPECT_EQ(catalog().size(), 9U);
  const CatalogEntry* camera = find_message(CameraFrame::kSubjectId);
  ASSERT_TRUE(camera != nullptr);
  EXPECT_EQ(static_cast<int>(camera->payload_size), 3080);
  EXPECT_EQ(static_cast<int>(camera->rate_hz), 60);
  EXPECT_EQ(static_cast<int>(camera->publisher_node_id), static_cast<int>(kHostNodeId));
  const CatalogEntry* motors = find_message(MotorCommand::kSubjectId);
  ASSERT_TRUE(motors != nullptr);
  EXPECT_EQ(static_cast<int>(motors->publisher_node_id), static_cast<int>(kFlightControllerNodeId));
  EXPECT_TRUE(find_message(4095) == nullptr);
  for (const CatalogEntry& e : catalog()) {
    EXPECT_TRUE(e.print != nullptr) << e.name;
    EXPECT_LE(static_cast<int>(e.subject_id), static_cast<int>(kMaxSubjectId));
    // An all-zero payload of the right size decodes for every message (zero is a valid enum).
    static std::array<std::uint8_t, kMaxPayloadSize> zeros{};
    CountingSink sink;
    EXPECT_TRUE(e.print(zeros.data(), e.payload_size, sink)) << e.name;
    EXPECT_GT(sink.fields, 0) << e.name;
    EXPECT_FALSE(e.print(zeros.data(), e.payload_size + 1U, sink)) << e.name;
  }
  CountingSink sink;
  ASSERT_TRUE(find_message(Imu::kSubjectId)->print(g_buffer.data(), Imu::kPayloadSize, sink));
  EXPECT_EQ(sink.fields, 7);  // step + 3 gyro + 3 accel
}

TEST(BusLoad, FrameBitCountsMatchTheWorkedExample) {
  // 64-byte frame: nominal 36 + 8 stuff + 12 = 56 bits (56 us at 1 Mbit/s);
  // data 1 + 4 + 512 + stuff (floor((36 + 5 + 512 - 1) / 4) - 8 = 130) + 4 + 21 + 7 + 1 = 680
  // bits (85 us at 8 Mbit/s) -> 141 us.
  const FrameBits b64 = canfd_frame_bits(64);
  EXPECT_EQ(b64.nominal_bits, 56U);
  EXPECT_EQ(b64.data_bits, 680U);
  EXPECT_EQ(frame_time_ps(64, BusTiming{}), 141'000'000U);
  // 16-byte frame (CRC-17): data 5 + 128 + (floor(168 / 4) - 8 = 34) + 4 + 17 + 6 + 1 = 195
  // bits = 24.375 us, + 56 us = 80.375 us.
  EXPECT_EQ(canfd_frame_bits(16).data_bits, 195U);
  EXPECT_EQ(frame_time_ps(16, BusTiming{}), 80'375'000U);
}

TEST(BusLoad, WholeSilTrafficStaysWithinSeventyPercent) {
  const BusLoad load = bus_load();
  std::uint32_t sum = 0;
  for (const MessageLoad& m : load.messages) sum += m.load_ppm;
  EXPECT_EQ(sum, load.total_ppm);
  EXPECT_LE(load.total_ppm, kBusLoadBudgetPpm) << "total ppm " << static_cast<int>(load.total_ppm);
  // The camera dominates: 49 frames of 64 bytes at 60 Hz = 49 * 141 us * 60 = 41.454 %.
  const MessageLoad& camera = load.messages[4];
  EXPECT_EQ(static_cast<int>(camera.subject_id), static_cast<int>(CameraFrame::kSubjectId));
  EXPECT_EQ(camera.frames_per_transfer, 49U);
  EXPECT_EQ(camera.load_ppm, 414'540U);
}

}  // namespace
