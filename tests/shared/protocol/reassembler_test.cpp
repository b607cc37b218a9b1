// Reassembler edge cases, by name (after libcanard's test list): CRC error, single bit flip,
// duplicate transfer-ID, wrong toggle, missing start, malformed empty frame, timeout at and
// past the boundary, session and subscription capacity.
#include "shared/protocol/cyphal_can.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

namespace {

using namespace cfn::proto;

constexpr std::uint16_t kSubject = 130;
constexpr std::uint16_t kOtherSubject = 100;
constexpr std::uint32_t kTimeoutUs = 10'000;
// 150 + 2 CRC = 152 -> 3 FD frames carrying 63, 63 and 26 bytes; the last frame (26 + tail =
// 27) is padded to 32, so the stream holds 5 padding bytes before the CRC.
constexpr std::size_t kPayloadSize = 150;
constexpr std::uint16_t kExtent = kPayloadSize;  // what a subscriber of a catalog message uses
constexpr std::uint8_t kSource = 10;

class ReassemblerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(rx.subscribe(Subscription{kSubject, kExtent, kTimeoutUs}));
    ASSERT_TRUE(rx.subscribe(Subscription{kOtherSubject, 16, kTimeoutUs}));
    for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(i * 7U + 3U);
  }

  // Segments `payload` into frames[0..2] with the given transfer-ID and source.
  void make_frames(std::uint8_t tid, std::uint8_t source = kSource) {
    TransferSegmenter seg(MessageId{Priority::Low, kSubject, source}, tid, payload.data(), payload.size(), 64);
    count = 0;
    while (count < frames.size() && seg.next(frames[count])) ++count;
  }

  RxResult offer(const Frame& f, std::uint64_t t) { return rx.accept(f, t, out); }

  bool payload_matches() const {
    if (out.payload_size != payload.size()) return false;
    for (std::size_t i = 0; i < payload.size(); ++i) {
      if (out.payload[i] != payload[i]) return false;
    }
    return true;
  }

  Reassembler<2, 3, kExtent> rx;
  std::array<std::uint8_t, kPayloadSize> payload{};
  std::array<Frame, 4> frames{};
  std::size_t count = 0;
  Transfer out{};
};

TEST_F(ReassemblerTest, MultiFrameTransferIsReassembledWithCrcStripped) {
  make_frames(4);
  ASSERT_EQ(count, 3U);
  EXPECT_EQ(static_cast<int>(offer(frames[0], 100)), static_cast<int>(RxResult::Accepted));
  EXPECT_EQ(static_cast<int>(offer(frames[1], 200)), static_cast<int>(RxResult::Accepted));
  ASSERT_EQ(static_cast<int>(offer(frames[2], 300)), static_cast<int>(RxResult::TransferComplete));
  EXPECT_TRUE(payload_matches());
  EXPECT_EQ(static_cast<int>(out.id.subject_id), static_cast<int>(kSubject));
  EXPECT_EQ(static_cast<int>(out.id.source_node_id), static_cast<int>(kSource));
  EXPECT_EQ(static_cast<int>(out.transfer_id), 4);
  EXPECT_EQ(out.timestamp_us, 100U);  // time of the first frame
  EXPECT_EQ(rx.counters().transfers, 1U);
}

TEST_F(ReassemblerTest, PaddingIsDeliveredUpToTheExtentAndCutBeyondIt) {
  // A subscriber with a larger extent sees the 5 padding zeros (Cyphal cannot tell them from
  // payload); the 150-byte extent above removes them. This one has room for 155.
  Reassembler<1, 1, 200> wide;
  ASSERT_TRUE(wide.subscribe(Subscription{kSubject, 200, kTimeoutUs}));
  make_frames(4);
  (void)wide.accept(frames[0], 0, out);
  (void)wide.accept(frames[1], 0, out);
  ASSERT_EQ(static_cast<int>(wide.accept(frames[2], 0, out)), static_cast<int>(RxResult::TransferComplete));
  EXPECT_EQ(out.payload_size, 155U);
  for (std::size_t i = kPayloadSize; i < 155; ++i) EXPECT_EQ(static_cast<int>(out.payload[i]), 0);
}

TEST_F(ReassemblerTest, SingleFramePaddingIsTruncatedToTheExtent) {
  // 19 payload bytes + tail = 20 bytes (a valid FD length). The subject's extent is 16, so the
  // receiver keeps the first 16 bytes: Cyphal's implicit truncation, which is also what drops
  // the CAN FD padding of a shorter message.
  std::array<std::uint8_t, 19> bytes{};
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i + 1U);
  TransferSegmenter seg(MessageId{Priority::Fast, kOtherSubject, 1}, 0, bytes.data(), bytes.size(), 64);
  Frame f;
  ASSERT_TRUE(seg.next(f));
  ASSERT_EQ(static_cast<int>(f.size), 20);
  ASSERT_EQ(static_cast<int>(offer(f, 0)), static_cast<int>(RxResult::TransferComplete));
  EXPECT_EQ(out.payload_size, 16U);
  EXPECT_EQ(static_cast<int>(out.payload[15]), 16);
}

TEST_F(ReassemblerTest, CrcErrorInTheCrcBytesIsRejectedAndCounted) {
  make_frames(1);
  frames[2].data[frames[2].size - 2U] ^= 0xFFU;  // low CRC byte, just before the tail
  EXPECT_EQ(static_cast<int>(offer(frames[0], 0)), static_cast<int>(RxResult::Accepted));
  EXPECT_EQ(static_cast<int>(offer(frames[1], 0)), static_cast<int>(RxResult::Accepted));
  EXPECT_EQ(static_cast<int>(offer(frames[2], 0)), static_cast<int>(RxResult::CrcError));
  EXPECT_EQ(rx.counters().crc_error, 1U);
  EXPECT_EQ(rx.counters().transfers, 0U);
}

TEST_F(ReassemblerTest, SingleBitFlipInTheMiddleFrameIsCaughtByTheCrc) {
  make_frames(1);
  frames[1].data[17] ^= 0x08U;
  (void)offer(frames[0], 0);
  (void)offer(frames[1], 0);
  EXPECT_EQ(static_cast<int>(offer(frames[2], 0)), static_cast<int>(RxResult::CrcError));
}

TEST_F(ReassemblerTest, DuplicateTransferIdIsRejectedInsideTheTimeoutIncludingTheBoundary) {
  make_frames(6);
  for (std::size_t i = 0; i < count; ++i) (void)offer(frames[i], 1000);
  ASSERT_EQ(rx.counters().transfers, 1U);
  // Same transfer again, exactly at the timeout boundary: still a duplicate.
  EXPECT_EQ(static_cast<int>(offer(frames[0], 1000 + kTimeoutUs)), static_cast<int>(RxResult::Duplicate));
  EXPECT_EQ(rx.counters().duplicate, 1U);
  // The rest of the duplicate has no transfer in progress.
  EXPECT_EQ(static_cast<int>(offer(frames[1], 1000 + kTimeoutUs)), static_cast<int>(RxResult::MissingStart));
  // One microsecond past the boundary the transfer-ID has expired and is accepted again.
  for (std::size_t i = 0; i < count; ++i) (void)offer(frames[i], 1001 + kTimeoutUs);
  EXPECT_EQ(rx.counters().transfers, 2U);
}

TEST_F(ReassemblerTest, RepeatedMiddleFrameIsAWrongToggleAndTheTransferStillCompletes) {
  make_frames(2);
  (void)offer(frames[0], 0);
  (void)offer(frames[1], 0);
  EXPECT_EQ(static_cast<int>(offer(frames[1], 0)), static_cast<int>(RxResult::WrongToggle));
  EXPECT_EQ(rx.counters().wrong_toggle, 1U);
  ASSERT_EQ(static_cast<int>(offer(frames[2], 0)), static_cast<int>(RxResult::TransferComplete));
  EXPECT_TRUE(payload_matches());
}

TEST_F(ReassemblerTest, StartFrameWithToggleZeroIsAWrongToggle) {
  make_frames(2);
  frames[0].data[63] = make_tail(Tail{true, false, false, 2});
  EXPECT_EQ(static_cast<int>(offer(frames[0], 0)), static_cast<int>(RxResult::WrongToggle));
}

TEST_F(ReassemblerTest, ContinuationWithoutStartIsMissingStart) {
  make_frames(3);
  EXPECT_EQ(static_cast<int>(offer(frames[1], 0)), static_cast<int>(RxResult::MissingStart));
  EXPECT_EQ(static_cast<int>(offer(frames[2], 0)), static_cast<int>(RxResult::MissingStart));
  EXPECT_EQ(rx.counters().missing_start, 2U);
  EXPECT_EQ(rx.active_sessions(), 0U);  // no session is opened without a start
  // A continuation of a different transfer-ID than the one in progress is also missing start.
  make_frames(3);
  (void)offer(frames[0], 0);
  Frame other = frames[1];
  other.data[other.size - 1U] = make_tail(Tail{false, false, false, 4});
  EXPECT_EQ(static_cast<int>(offer(other, 0)), static_cast<int>(RxResult::MissingStart));
}

TEST_F(ReassemblerTest, MalformedFramesAreRejected) {
  Frame empty;
  empty.can_id = make_message_can_id(MessageId{Priority::Low, kSubject, kSource});
  empty.size = 0;  // no tail byte
  EXPECT_EQ(static_cast<int>(offer(empty, 0)), static_cast<int>(RxResult::Malformed));
  Frame bad_length = empty;
  bad_length.size = 9;  // not a CAN FD length
  EXPECT_EQ(static_cast<int>(offer(bad_length, 0)), static_cast<int>(RxResult::Malformed));
  Frame service = empty;
  service.size = 1;
  service.data[0] = 0xE0;
  service.can_id |= 1U << 25;
  EXPECT_EQ(static_cast<int>(offer(service, 0)), static_cast<int>(RxResult::Malformed));
  Frame lone_start = empty;  // multi-frame start carrying no bytes
  lone_start.size = 1;
  lone_start.data[0] = make_tail(Tail{true, false, true, 0});
  EXPECT_EQ(static_cast<int>(offer(lone_start, 0)), static_cast<int>(RxResult::Malformed));
  EXPECT_EQ(rx.counters().malformed, 4U);
}

TEST_F(ReassemblerTest, StaleTransferTimesOutPastTheBoundaryOnly) {
  make_frames(5);
  (void)offer(frames[0], 0);
  EXPECT_EQ(static_cast<int>(offer(frames[1], kTimeoutUs)), static_cast<int>(RxResult::Accepted));
  EXPECT_EQ(static_cast<int>(offer(frames[2], kTimeoutUs + 1)), static_cast<int>(RxResult::TimedOut));
  EXPECT_EQ(rx.counters().timed_out, 1U);
  EXPECT_EQ(rx.counters().transfers, 0U);
}

TEST_F(ReassemblerTest, SessionsAndSubscriptionsHaveFixedCapacity) {
  // Three sessions fit; a fourth source node gets OutOfSessions.
  for (std::uint8_t node = 1; node <= 3; ++node) {
    make_frames(0, node);
    EXPECT_EQ(static_cast<int>(offer(frames[0], 0)), static_cast<int>(RxResult::Accepted));
  }
  EXPECT_EQ(rx.active_sessions(), 3U);
  make_frames(0, 4);
  EXPECT_EQ(static_cast<int>(offer(frames[0], 0)), static_cast<int>(RxResult::OutOfSessions));
  EXPECT_EQ(rx.counters().out_of_sessions, 1U);
  EXPECT_FALSE(rx.subscribe(Subscription{7, 8, 1}));  // table of 2 is full
  Reassembler<2, 1, 8> small;
  EXPECT_FALSE(small.subscribe(Subscription{7, 9, 1}));  // extent larger than the buffer
  EXPECT_TRUE(small.subscribe(Subscription{7, 8, 1}));
  EXPECT_FALSE(small.subscribe(Subscription{7, 8, 1}));  // already subscribed
}

TEST_F(ReassemblerTest, SessionsOfSilentSourcesExpireByTheTransferTimeout) {
  // Stray start frames from three nodes fill the table; inside the timeout (boundary included)
  // a fourth node is still refused, strictly past it the stale slot is reused and the new
  // node's transfer completes.
  for (std::uint8_t node = 1; node <= 3; ++node) {
    make_frames(0, node);
    ASSERT_EQ(static_cast<int>(offer(frames[0], 0)), static_cast<int>(RxResult::Accepted));
  }
  make_frames(0, 4);
  EXPECT_EQ(static_cast<int>(offer(frames[0], kTimeoutUs)), static_cast<int>(RxResult::OutOfSessions));
  const std::uint64_t later = kTimeoutUs + 1;
  EXPECT_EQ(static_cast<int>(offer(frames[0], later)), static_cast<int>(RxResult::Accepted));
  EXPECT_EQ(static_cast<int>(offer(frames[1], later)), static_cast<int>(RxResult::Accepted));
  EXPECT_EQ(static_cast<int>(offer(frames[2], later)), static_cast<int>(RxResult::TransferComplete));
  EXPECT_EQ(rx.active_sessions(), 3U);
}

TEST_F(ReassemblerTest, InterleavedSourcesReassembleIndependently) {
  make_frames(1, 1);
  const std::array<Frame, 4> from_one = frames;
  make_frames(9, 2);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(static_cast<int>(offer(from_one[i], 0)), static_cast<int>(RxResult::Accepted));
    EXPECT_EQ(static_cast<int>(offer(frames[i], 0)), static_cast<int>(RxResult::Accepted));
  }
  ASSERT_EQ(static_cast<int>(offer(from_one[2], 0)), static_cast<int>(RxResult::TransferComplete));
  EXPECT_EQ(static_cast<int>(out.id.source_node_id), 1);
  EXPECT_TRUE(payload_matches());
  ASSERT_EQ(static_cast<int>(offer(frames[2], 0)), static_cast<int>(RxResult::TransferComplete));
  EXPECT_EQ(static_cast<int>(out.id.source_node_id), 2);
  EXPECT_EQ(static_cast<int>(out.transfer_id), 9);
}

TEST_F(ReassemblerTest, UnsubscribedSubjectIsCountedAndDropped) {
  const std::uint8_t b = 0;
  TransferSegmenter seg(MessageId{Priority::Low, 999, 1}, 0, &b, 1, 64);
  Frame f;
  ASSERT_TRUE(seg.next(f));
  EXPECT_EQ(static_cast<int>(offer(f, 0)), static_cast<int>(RxResult::NotSubscribed));
  EXPECT_EQ(rx.counters().not_subscribed, 1U);
  EXPECT_EQ(rx.counters().frames, 1U);
}

TEST_F(ReassemblerTest, NewStartAbandonsAnUnfinishedTransfer) {
  make_frames(1);
  (void)offer(frames[0], 0);
  make_frames(2);  // the sender moved on to transfer-ID 2
  for (std::size_t i = 0; i < count; ++i) (void)offer(frames[i], 10);
  EXPECT_EQ(rx.counters().transfers, 1U);
  EXPECT_EQ(static_cast<int>(out.transfer_id), 2);
  EXPECT_TRUE(payload_matches());
}

}  // namespace
