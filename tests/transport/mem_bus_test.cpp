// The in-process bus: delivery between endpoints of one hub, and fault injection that is a
// pure function of the seed.
#include "shared/protocol/messages.hpp"
#include "transport/bus.hpp"
#include "transport/mem_bus.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <vector>

namespace cfn::transport {
namespace {

using namespace std::chrono_literals;

CanFrame numbered(std::uint8_t n) {
  CanFrame f;
  f.id = 0x1000U + n;
  f.len = 8;
  for (std::uint8_t i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(n + i);
  return f;
}

std::vector<CanFrame> drain(Bus& bus) {
  std::vector<CanFrame> out;
  while (auto f = bus.receive(0us)) out.push_back(*f);
  return out;
}

// Sends 200 numbered frames from an endpoint with `faults` and returns what the peer got.
std::vector<CanFrame> run(const FaultConfig& faults, const std::string& hub) {
  MemBus tx(MemHub::named(hub), hub, faults);
  MemBus rx(MemHub::named(hub), hub);
  for (int i = 0; i < 200; ++i) tx.send(numbered(static_cast<std::uint8_t>(i)));
  tx.flush_held();
  return drain(rx);
}

TEST(MemBus, DeliversToEveryOtherEndpointButNotBackToTheSender) {
  auto a = open_bus("mem:deliver");
  auto b = open_bus("mem:deliver");
  auto c = open_bus("mem:deliver");
  auto elsewhere = open_bus("mem:another-hub");
  a->send(numbered(1));
  EXPECT_FALSE(a->receive(0us).has_value());
  ASSERT_TRUE(b->receive(0us).has_value());
  auto got = c->receive(1000us);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(*got, numbered(1));
  EXPECT_FALSE(elsewhere->receive(0us).has_value());
  EXPECT_EQ(a->stats().sent, 1U);
  EXPECT_EQ(c->stats().received, 1U);
  EXPECT_EQ(a->spec(), "mem:deliver");
}

TEST(MemBus, SameSeedGivesTheSameFaultsAndAnotherSeedDiffers) {
  FaultConfig f;
  f.seed = 42;
  f.drop = 0.1;
  f.duplicate = 0.1;
  f.reorder = 0.1;
  f.delay = 0.05;
  f.flip = 0.1;
  const auto first = run(f, "seed-a");
  const auto second = run(f, "seed-b");
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t i = 0; i < first.size(); ++i) EXPECT_EQ(first[i], second[i]) << "frame " << i;
  f.seed = 43;
  const auto other = run(f, "seed-c");
  bool differs = other.size() != first.size();
  for (std::size_t i = 0; !differs && i < other.size(); ++i) differs = other[i] != first[i];
  EXPECT_TRUE(differs);
}

TEST(MemBus, DropAndDuplicateAtProbabilityOne) {
  FaultConfig drop_all;
  drop_all.drop = 1.0;
  EXPECT_TRUE(run(drop_all, "drop").empty());
  FaultConfig dup_all;
  dup_all.duplicate = 1.0;
  const auto got = run(dup_all, "dup");
  ASSERT_EQ(got.size(), 400U);
  EXPECT_EQ(got[0], numbered(0));
  EXPECT_EQ(got[1], numbered(0));
  EXPECT_EQ(got[2], numbered(1));
}

TEST(MemBus, DelayHoldsEachFrameForDelayFramesSends) {
  MemBus tx(MemHub::named("delay"), "delay", FaultConfig{1, 0, 0, 0, 1.0, 0, 3});
  MemBus rx(MemHub::named("delay"), "delay");
  for (std::uint8_t i = 0; i < 3; ++i) tx.send(numbered(i));
  EXPECT_TRUE(drain(rx).empty());  // all three still held
  tx.send(numbered(3));            // frame 0 has now waited for 3 further sends
  auto got = drain(rx);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0], numbered(0));
  tx.flush_held();
  got = drain(rx);
  ASSERT_EQ(got.size(), 3U);
  EXPECT_EQ(got[2], numbered(3));
  EXPECT_EQ(tx.fault_counts().delayed, 4U);
}

TEST(MemBus, ReorderSwapsAFrameWithTheNextOne) {
  // Reorder probability 0.5 over 50 frames: some frames arrive after their successor, none is
  // lost once the held ones are flushed.
  MemBus tx(MemHub::named("reorder"), "reorder", FaultConfig{7, 0, 0, 0.5, 0, 0, 5});
  MemBus rx(MemHub::named("reorder"), "reorder");
  for (std::uint8_t i = 0; i < 50; ++i) tx.send(numbered(i));
  tx.flush_held();
  const auto got = drain(rx);
  ASSERT_EQ(got.size(), 50U);  // nothing lost
  int out_of_order = 0;
  for (std::size_t i = 1; i < got.size(); ++i) out_of_order += got[i].id < got[i - 1].id ? 1 : 0;
  EXPECT_GT(out_of_order, 0);
  EXPECT_GT(tx.fault_counts().reordered, 0U);
}

TEST(MemBus, FlipInvertsExactlyOneBit) {
  FaultConfig flip_all;
  flip_all.flip = 1.0;
  const auto got = run(flip_all, "flip");
  ASSERT_EQ(got.size(), 200U);
  for (std::size_t i = 0; i < got.size(); ++i) {
    const CanFrame sent = numbered(static_cast<std::uint8_t>(i));
    int bits = 0;
    for (std::size_t b = 0; b < 8; ++b) bits += __builtin_popcount(unsigned{sent.data[b]} ^ got[i].data[b]);
    EXPECT_EQ(bits, 1) << "frame " << i;
  }
}

TEST(MemBus, FlippedCameraFramesNeverReachTheApplication) {
  // End to end: camera transfers over a bus that flips bits; the reassembler's CRC rejects
  // every corrupted transfer and passes every clean one unchanged.
  FaultConfig faults;
  faults.seed = 5;
  faults.flip = 0.01;
  MemBus tx(MemHub::named("camera"), "camera", faults);
  MemBus rx(MemHub::named("camera"), "camera");
  static proto::Reassembler<1, 1, proto::CameraFrame::kPayloadSize> reassembler;
  ASSERT_TRUE(reassembler.subscribe(proto::Subscription{proto::CameraFrame::kSubjectId,
                                                        proto::CameraFrame::kPayloadSize, 100'000}));
  static std::array<std::uint8_t, proto::CameraFrame::kPayloadSize> payload{};
  int clean = 0;
  for (std::uint8_t k = 0; k < 20; ++k) {
    proto::CameraFrame image;
    image.frame_index = k;
    for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = static_cast<std::uint8_t>(i + k);
    proto::encode(image, payload.data(), payload.size());
    auto seg = proto::make_segmenter<proto::CameraFrame>(k, payload.data(), payload.size());
    proto::Frame f;
    while (seg.next(f)) tx.send(from_protocol(f));
    while (auto got = rx.receive(std::chrono::microseconds(0))) {
      proto::Transfer t;
      if (reassembler.accept(to_protocol(*got), k * 16'667U, t) == proto::RxResult::TransferComplete) {
        proto::CameraFrame decoded;
        ASSERT_TRUE(proto::decode(t.payload, t.payload_size, decoded));
        EXPECT_EQ(decoded.frame_index, k);
        for (std::size_t i = 0; i < image.pixels.size(); ++i) ASSERT_EQ(decoded.pixels[i], image.pixels[i]);
        ++clean;
      }
    }
  }
  // At 1 % per frame and 49 frames, about 2 in 5 transfers are hit: mostly CRC errors, and a
  // flip in a tail byte shows up as a toggle / start error instead. None is delivered.
  EXPECT_GT(tx.fault_counts().flipped, 0U);
  EXPECT_GT(reassembler.counters().crc_error, 0U);
  EXPECT_GT(clean, 0);
  EXPECT_LT(clean, 20);
}

TEST(MemBus, RejectsProbabilitiesOutsideZeroToOne) {
  try {
    open_bus("mem:bad?drop=1.5");
    FAIL() << "expected TransportError";
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("drop"), std::string::npos) << e.what();
  }
  EXPECT_THROW(open_bus("mem:bad?wobble=0.1"), TransportError);
  EXPECT_THROW(open_bus("mem:bad?flip=x"), TransportError);
  EXPECT_NO_THROW(open_bus("mem:good?seed=3&drop=0.2&flip=0.1&delay_frames=2"));
}

}  // namespace
}  // namespace cfn::transport
