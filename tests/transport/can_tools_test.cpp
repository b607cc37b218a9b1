// The CAN tools' library: decoding a log into named transfers (multi-frame reassembled) and
// recording a bus with simulated-time stamps.
#include "transport/can_tools.hpp"
#include "transport/mem_bus.hpp"

#include <gtest/gtest.h>

#include <sstream>
#include <string>

namespace cfn::transport {
namespace {

using namespace std::chrono_literals;

template <typename Msg>
void publish(Bus& bus, const Msg& msg, std::uint8_t tid) {
  static std::array<std::uint8_t, proto::kMaxPayloadSize> payload{};
  const std::size_t n = proto::encode(msg, payload.data(), payload.size());
  ASSERT_EQ(n, Msg::kPayloadSize);
  auto seg = proto::make_segmenter<Msg>(tid, payload.data(), n);
  proto::Frame f;
  while (seg.next(f)) bus.send(from_protocol(f));
}

TEST(CanTools, RecordStampsFramesWithSimulatedClockTime) {
  auto host = open_bus("mem:record");
  auto recorder = open_bus("mem:record");
  for (std::uint32_t step = 1; step <= 3; ++step) {
    publish(*host, proto::ClockTick{step, step * 2000ULL}, static_cast<std::uint8_t>(step));
    proto::MotorCommand m;
    m.step_echo = step;
    publish(*host, m, static_cast<std::uint8_t>(step));
  }
  std::ostringstream log;
  const RecordSummary s = record(*recorder, log, 6, 1000us);
  EXPECT_EQ(s.frames, 6U);
  EXPECT_EQ(s.last_time_us, 6000U);
  std::istringstream in(log.str());
  CandumpReader reader(in, "recorded");
  const std::uint64_t expected[] = {2000, 2000, 4000, 4000, 6000, 6000};
  for (std::uint64_t t : expected) {
    const auto r = reader.next();
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->timestamp_us, t);
  }
}

TEST(CanTools, DecodeNamesEachTransferAndReassemblesTheCamera) {
  auto host = open_bus("mem:decode");
  auto recorder = open_bus("mem:decode");
  publish(*host, proto::ClockTick{7, 14'000}, 0);
  static proto::CameraFrame image;
  image.step = 7;
  image.frame_index = 1;
  image.pixels[0] = 0xAB;
  publish(*host, image, 0);
  proto::Imu imu;
  imu.step = 7;
  imu.gyro_q16 = {65536, -32768, 0};
  publish(*host, imu, 0);
  std::ostringstream log;
  record(*recorder, log, 0, 1000us);
  std::istringstream in(log.str());
  std::ostringstream out;
  const DecodeSummary s = decode_log(in, "decode.log", out);
  EXPECT_EQ(s.frames, 1U + 49U + 1U);
  EXPECT_EQ(s.transfers, 3U);
  EXPECT_EQ(s.undecodable, 0U);
  const std::string text = out.str();
  EXPECT_NE(text.find("0.014000 ClockTick subject=100 src=1 tid=0 step=7 time_us=14000"), std::string::npos) << text;
  EXPECT_NE(text.find("CameraFrame subject=130 src=1 tid=0 step=7 frame_index=1 pixels=<3072 bytes: AB 00"),
            std::string::npos) << text;
  EXPECT_NE(text.find("Imu subject=110 src=1 tid=0 step=7 gyro=[1.00000, -0.50000, 0.00000]"), std::string::npos) << text;
  EXPECT_NE(text.find("# frames=51 transfers=3"), std::string::npos) << text;
}

TEST(CanTools, DecodeReportsTheBadLine) {
  std::istringstream in("(0000000000.000001) can0 08606401##1E0\nnot a frame\n");
  std::ostringstream out;
  try {
    decode_log(in, "broken.log", out);
    FAIL() << "expected CandumpError";
  } catch (const CandumpError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.log:2"), std::string::npos) << e.what();
  }
}

TEST(CanTools, LoadTableShowsEveryMessageAndTheBudget) {
  std::ostringstream out;
  print_bus_load(out);
  const std::string text = out.str();
  for (const proto::CatalogEntry& e : proto::catalog()) EXPECT_NE(text.find(e.name), std::string::npos) << e.name;
  EXPECT_NE(text.find("(budget 70 %: ok)"), std::string::npos) << text;
}

}  // namespace
}  // namespace cfn::transport
