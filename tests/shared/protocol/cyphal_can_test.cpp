// Cyphal/CAN v1.0 framing checked against frames worked out by hand from the specification
// (section 4.2: CAN ID layout, tail byte, multi-frame CRC and CAN FD padding).
#include "shared/protocol/cyphal_can.hpp"
#include "shared/protocol/messages.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

namespace {

using namespace cfn::proto;

void expect_bytes(const Frame& f, const std::uint8_t* expected, std::size_t n) {
  ASSERT_EQ(static_cast<int>(f.size), static_cast<int>(n));
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(static_cast<int>(f.data[i]), static_cast<int>(expected[i])) << "byte " << static_cast<int>(i);
  }
}

// The CRC by its definition, one bit at a time: the reference for the table-driven one.
std::uint16_t crc_bitwise(const std::uint8_t* data, std::size_t size, std::uint16_t crc = 0xFFFFU) {
  for (std::size_t i = 0; i < size; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (data[i] << 8U));
    for (int bit = 0; bit < 8; ++bit) {
      crc = static_cast<std::uint16_t>((crc & 0x8000U) != 0U ? (crc << 1U) ^ 0x1021U : crc << 1U);
    }
  }
  return crc;
}

std::uint8_t pseudo_random_byte(std::uint32_t& x) {
  x = x * 1664525U + 1013904223U;
  return static_cast<std::uint8_t>(x >> 24U);
}

TEST(CanFdLength, DlcCodesMapToTheFdLengthTable) {
  constexpr std::array<int, 16> lengths{0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    EXPECT_EQ(static_cast<int>(dlc_to_length(dlc)), lengths[dlc]) << "dlc " << static_cast<int>(dlc);
    EXPECT_EQ(static_cast<int>(length_to_dlc(static_cast<std::size_t>(lengths[dlc]))), static_cast<int>(dlc));
  }
  EXPECT_EQ(static_cast<int>(length_to_dlc(9)), 0xFF);
  EXPECT_FALSE(is_valid_frame_length(13));
  EXPECT_EQ(static_cast<int>(round_up_frame_length(13)), 16);
  EXPECT_EQ(static_cast<int>(round_up_frame_length(49)), 64);
  EXPECT_EQ(static_cast<int>(round_up_frame_length(8)), 8);
  EXPECT_EQ(static_cast<int>(round_up_frame_length(65)), 0xFF);
}

TEST(TransferCrc, MatchesTheCcittFalseCheckValueAndHasZeroResidue) {
  // The catalogue check value of CRC-16/CCITT-FALSE over ASCII "123456789" is 0x29B1.
  const std::uint8_t digits[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(static_cast<int>(crc16_ccitt_false(digits, 9)), 0x29B1);
  // Feeding the CRC big-endian after the data leaves residue 0 (what the receiver checks).
  const std::uint8_t crc_be[] = {0x29, 0xB1};
  EXPECT_EQ(static_cast<int>(crc16_ccitt_false(crc_be, 2, crc16_ccitt_false(digits, 9))), 0);
}

TEST(MessageCanId, PacksPrioritySubjectAndSourceIntoTheV1Layout) {
  // priority Fast = 2 -> bits 28..26: 2 << 26            = 0x0800'0000
  // reserved bits 22 and 21 sent as 1: 3 << 21           = 0x0060'0000
  // subject-ID 100 -> bits 20..8: 100 << 8 = 0x6400      = 0x0000'6400
  // source node-ID 1 -> bits 6..0                        = 0x0000'0001
  //                                                  sum = 0x0860'6401
  EXPECT_EQ(make_message_can_id(MessageId{Priority::Fast, 100, 1}), 0x08606401U);
  // Priority Low = 5, subject 130, node 10: 0x1400'0000 | 0x0060'0000 | 0x8200 | 0x0A
  EXPECT_EQ(make_message_can_id(MessageId{Priority::Low, 130, 10}), 0x1460820AU);
  MessageId id;
  ASSERT_EQ(static_cast<int>(parse_message_can_id(0x1460820AU, id)), static_cast<int>(IdStatus::Message));
  EXPECT_EQ(static_cast<int>(id.priority), 5);
  EXPECT_EQ(static_cast<int>(id.subject_id), 130);
  EXPECT_EQ(static_cast<int>(id.source_node_id), 10);
  EXPECT_EQ(static_cast<int>(parse_message_can_id(0x08606401U | (1U << 25), id)), static_cast<int>(IdStatus::Service));
  EXPECT_EQ(static_cast<int>(parse_message_can_id(0x08606401U | (1U << 24), id)), static_cast<int>(IdStatus::Anonymous));
  EXPECT_EQ(static_cast<int>(parse_message_can_id(0x08606401U | (1U << 23), id)), static_cast<int>(IdStatus::ReservedBitSet));
  EXPECT_EQ(static_cast<int>(parse_message_can_id(0x08606401U | (1U << 7), id)), static_cast<int>(IdStatus::ReservedBitSet));
}

TEST(TailByte, PacksStartEndToggleAndTransferId) {
  // start 0x80 | end 0x40 | toggle 0x20 | transfer-ID 5 = 0xE5
  EXPECT_EQ(static_cast<int>(make_tail(Tail{true, true, true, 5})), 0xE5);
  // middle frame, toggle 0, transfer-ID 31 = 0x1F
  EXPECT_EQ(static_cast<int>(make_tail(Tail{false, false, false, 31})), 0x1F);
  const Tail t = parse_tail(0xA3);  // start, toggle, transfer-ID 3
  EXPECT_TRUE(t.start);
  EXPECT_FALSE(t.end);
  EXPECT_TRUE(t.toggle);
  EXPECT_EQ(static_cast<int>(t.transfer_id), 3);
}

TEST(SingleFrameTransfer, ClockTickIsOnePaddedFdFrameByteForByte) {
  // ClockTick{step 1, time_us 2000}: payload 12 bytes little-endian
  //   step    01 00 00 00
  //   time_us 2000 = 0x07D0 -> D0 07 00 00 00 00 00 00
  // + tail = 13 bytes, not an FD length -> padded to 16 with 3 zeros before the tail.
  // tail: start, end, toggle 1, transfer-ID 7 -> 0x80 | 0x40 | 0x20 | 0x07 = 0xE7
  ClockTick tick;
  tick.step = 1;
  tick.time_us = 2000;
  std::array<std::uint8_t, ClockTick::kPayloadSize> payload{};
  ASSERT_EQ(encode(tick, payload.data(), payload.size()), ClockTick::kPayloadSize);
  TransferSegmenter seg = make_segmenter<ClockTick>(7, payload.data(), payload.size());
  Frame f;
  ASSERT_TRUE(seg.next(f));
  EXPECT_EQ(f.can_id, 0x08606401U);  // see MessageCanId test
  const std::uint8_t expected[] = {0x01, 0x00, 0x00, 0x00, 0xD0, 0x07, 0x00, 0x00,
                                   0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xE7};
  expect_bytes(f, expected, sizeof expected);
  EXPECT_FALSE(seg.next(f));
}

TEST(MultiFrameTransfer, ClassicCanSplitsSevenBytesPerFrameAndAppendsCrcBigEndian) {
  // Payload "123456789" (9 bytes) at MTU 8: 7 transfer bytes per frame.
  // stream = payload + CRC 0x29B1 (big-endian: 29 B1) = 11 bytes -> 2 frames.
  // frame 0: 31 32 33 34 35 36 37 | tail start, toggle 1, transfer-ID 0 = 0xA0
  // frame 1: 38 39 29 B1          | tail end, toggle 0, transfer-ID 0     = 0x40
  // Classic lengths 5 and 8 are valid, so there is no padding.
  const std::uint8_t digits[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  TransferSegmenter seg(MessageId{Priority::Nominal, 42, 10}, 0, digits, 9, kClassicMaxLength);
  EXPECT_EQ(seg.frames_total(), 2U);
  Frame f;
  ASSERT_TRUE(seg.next(f));
  // Nominal 4 << 26 = 0x1000'0000, | 0x0060'0000, | 42 << 8 = 0x2A00, | 10 = 0x1060'2A0A
  EXPECT_EQ(f.can_id, 0x10602A0AU);
  const std::uint8_t f0[] = {0x31, 0x32, 0x33, 0x34, 0x35, 0x36, 0x37, 0xA0};
  expect_bytes(f, f0, sizeof f0);
  ASSERT_TRUE(seg.next(f));
  const std::uint8_t f1[] = {0x38, 0x39, 0x29, 0xB1, 0x40};
  expect_bytes(f, f1, sizeof f1);
  EXPECT_FALSE(seg.next(f));
}

TEST(MultiFrameTransfer, FdPaddingGoesBeforeTheCrcAndIsCovered) {
  // Payload 00 01 .. 45 (70 bytes) at MTU 64: frame 0 carries 63 bytes (00..3E) + tail 0xA9
  // (start, toggle, transfer-ID 9). Left: 7 payload bytes + 2 CRC + tail = 10 -> next FD
  // length 12, so 2 zero padding bytes go after the payload, before the CRC.
  // CRC-16/CCITT-FALSE over 00..45 00 00 = 0x2071 (python: binascii.crc_hqx(data, 0xFFFF)).
  // frame 1: 3F 40 41 42 43 44 45 00 00 20 71 | tail end, toggle 0, id 9 = 0x49
  std::array<std::uint8_t, 70> payload{};
  for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(i);
  TransferSegmenter seg(MessageId{Priority::Nominal, 42, 10}, 9, payload.data(), payload.size(), 64);
  Frame f;
  ASSERT_TRUE(seg.next(f));
  ASSERT_EQ(static_cast<int>(f.size), 64);
  for (int i = 0; i < 63; ++i) EXPECT_EQ(static_cast<int>(f.data[static_cast<std::size_t>(i)]), i);
  EXPECT_EQ(static_cast<int>(f.data[63]), 0xA9);
  ASSERT_TRUE(seg.next(f));
  const std::uint8_t f1[] = {0x3F, 0x40, 0x41, 0x42, 0x43, 0x44, 0x45, 0x00, 0x00, 0x20, 0x71, 0x49};
  expect_bytes(f, f1, sizeof f1);
  EXPECT_FALSE(seg.next(f));
  EXPECT_EQ(wire_bytes(70, 64), 76U);
}

TEST(TransferId, CounterWrapsFrom31To0AndTailCarriesIt) {
  TransferIdCounter counter;
  for (int i = 0; i < 31; ++i) (void)counter.next();
  EXPECT_EQ(static_cast<int>(counter.next()), 31);
  EXPECT_EQ(static_cast<int>(counter.next()), 0);  // wrap at 32
  const std::uint8_t one = 0;
  Frame f;
  TransferSegmenter last(MessageId{Priority::Nominal, 1, 1}, 31, &one, 1, 64);
  ASSERT_TRUE(last.next(f));
  EXPECT_EQ(static_cast<int>(f.data[1]), 0xFF);  // start|end|toggle|31
  TransferSegmenter wrapped(MessageId{Priority::Nominal, 1, 1}, 32, &one, 1, 64);  // 32 mod 32
  ASSERT_TRUE(wrapped.next(f));
  EXPECT_EQ(static_cast<int>(f.data[1]), 0xE0);
}

TEST(MultiFrameTransfer, CameraFrameTogglesFromOneAndFlagsOnlyFirstAndLast) {
  // 3080 payload + 2 CRC = 3082 = 48 * 63 + 58 -> 49 frames; the last has 58 + tail = 59 bytes
  // and is padded to 64 (5 zeros before the CRC).
  EXPECT_EQ(frame_count(CameraFrame::kPayloadSize, 64), 49U);
  std::array<std::uint8_t, CameraFrame::kPayloadSize> payload{};
  TransferSegmenter seg = make_segmenter<CameraFrame>(3, payload.data(), payload.size());
  Frame f;
  int index = 0;
  while (seg.next(f)) {
    const Tail t = parse_tail(f.data[f.size - 1U]);
    EXPECT_EQ(static_cast<int>(f.size), 64) << "frame " << index;
    EXPECT_EQ(t.start, index == 0) << "frame " << index;
    EXPECT_EQ(t.end, index == 48) << "frame " << index;
    EXPECT_EQ(t.toggle, index % 2 == 0) << "frame " << index;
    EXPECT_EQ(static_cast<int>(t.transfer_id), 3);
    ++index;
  }
  EXPECT_EQ(index, 49);
}

TEST(TransferCrc, TheTableGivesTheBitwiseDefinitionsValueForAnyDataAndStart) {
  std::uint32_t x = 7;
  std::array<std::uint8_t, 700> data{};
  for (std::uint8_t& b : data) b = pseudo_random_byte(x);
  for (std::size_t size = 0; size <= data.size(); size += 7) {
    const auto start = static_cast<std::uint16_t>(pseudo_random_byte(x) << 8U | pseudo_random_byte(x));
    ASSERT_EQ(crc16_ccitt_false(data.data(), size, start), crc_bitwise(data.data(), size, start)) << size;
  }
  for (int top = 0; top < 256; ++top) {  // every table entry, from every register top byte
    const std::uint8_t zero = 0;
    const auto start = static_cast<std::uint16_t>(top << 8U);
    ASSERT_EQ(crc16_ccitt_false(&zero, 1, start), crc_bitwise(&zero, 1, start)) << top;
  }
}

// Every payload size against the specification's byte stream: payload, zero padding (CAN FD),
// the CRC over both big-endian, cut into MTU-1 chunks each closed by its tail byte. This covers
// the CRC split over two frames and a last frame holding only CRC bytes.
TEST(Segmenter, FramesCarryTheTransferStreamForEveryPayloadSize) {
  std::uint32_t x = 11;
  std::array<std::uint8_t, 400> payload{};
  for (std::uint8_t& b : payload) b = pseudo_random_byte(x);
  for (const std::size_t mtu : {kClassicMaxLength, kCanFdMaxLength}) {
    for (std::size_t size = 0; size <= payload.size(); ++size) {
      std::vector<std::uint8_t> stream(payload.begin(), payload.begin() + static_cast<std::ptrdiff_t>(size));
      const std::size_t per_frame = mtu - 1U;
      const bool single = size <= per_frame;
      if (!single) {
        const std::size_t frames = (size + 2U + per_frame - 1U) / per_frame;
        const std::size_t last = size + 2U - (frames - 1U) * per_frame;
        stream.resize(size + round_up_frame_length(last + 1U) - (last + 1U), 0);  // padding
        const std::uint16_t crc = crc_bitwise(stream.data(), stream.size());
        stream.push_back(static_cast<std::uint8_t>(crc >> 8U));
        stream.push_back(static_cast<std::uint8_t>(crc & 0xFFU));
      } else {
        stream.resize(round_up_frame_length(size + 1U) - 1U, 0);
      }
      TransferSegmenter seg(MessageId{Priority::Nominal, 42, 10}, 5, payload.data(), size, mtu);
      Frame f;
      std::size_t at = 0, index = 0;
      bool toggle = true;
      while (seg.next(f)) {
        ASSERT_GE(f.size, 1U);
        const std::size_t n = f.size - 1U;
        ASSERT_LE(at + n, stream.size()) << "mtu " << mtu << " size " << size;
        for (std::size_t i = 0; i < n; ++i)
          ASSERT_EQ(f.data[i], stream[at + i]) << "mtu " << mtu << " size " << size << " frame " << index << " byte " << i;
        at += n;
        const std::uint8_t tail = f.data[n];
        EXPECT_EQ((tail & 0x80U) != 0U, index == 0);
        EXPECT_EQ((tail & 0x40U) != 0U, at == stream.size());
        EXPECT_EQ((tail & 0x20U) != 0U, toggle);
        EXPECT_EQ(tail & 0x1FU, 5U);
        toggle = !toggle;
        ++index;
      }
      EXPECT_EQ(at, stream.size()) << "mtu " << mtu << " size " << size;
      EXPECT_EQ(index, seg.frames_total());
    }
  }
}

TEST(Segmenter, RejectsAnMtuThatIsNeitherClassicNorFd) {
  const std::uint8_t b = 1;
  TransferSegmenter seg(MessageId{}, 0, &b, 1, 32);
  Frame f;
  EXPECT_EQ(seg.frames_total(), 0U);
  EXPECT_FALSE(seg.next(f));
}

}  // namespace
