// cannelloni's UDP format version 2 (several CAN frames per datagram), without any socket:
// the exact bytes of a datagram, packing up to a size, and every way a datagram is refused.
#include "transport/cannelloni.hpp"

#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

namespace cfn::transport {
namespace {

CanFrame make(std::uint32_t id, std::uint8_t len, bool fd, bool extended, bool brs) {
  CanFrame f;
  f.id = id;
  f.len = len;
  f.fd = fd;
  f.extended = extended;
  f.brs = fd && brs;
  for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  return f;
}

std::vector<std::uint8_t> pack_all(const std::vector<CanFrame>& frames, std::uint8_t seq) {
  std::vector<std::uint8_t> out(kCannelloniMaxDatagramBytes);
  const CannelloniPacked p = pack_cannelloni(frames.data(), frames.size(), seq, out.data(), out.size());
  EXPECT_EQ(p.frames, frames.size());
  out.resize(p.bytes);
  return out;
}

std::string refusal(const std::vector<std::uint8_t>& d) {
  std::array<CanFrame, 8> out{};
  std::string why;
  const auto n = unpack_cannelloni(d.data(), d.size(), out.data(), out.size(), &why);
  EXPECT_FALSE(n.has_value()) << "accepted a datagram that should be refused";
  return why;
}

TEST(CannelloniCodec, ADatagramHasTheHeaderAndLinuxCanIdsBigEndian) {
  const std::vector<CanFrame> frames{
      make(0x1460820A, 2, /*fd=*/true, /*extended=*/true, /*brs=*/true),  // Cyphal's kind of frame
      make(0x123, 1, /*fd=*/false, /*extended=*/false, false),             // classic, 11-bit
      make(0x1FFFFFFF, 0, /*fd=*/false, /*extended=*/true, false)};         // classic, 29-bit, empty
  const std::vector<std::uint8_t> expected{
      0x02, 0x00, 0x07, 0x00, 0x03,              // version 2, DATA, sequence 7, 3 frames
      0x94, 0x60, 0x82, 0x0A, 0x82, 0x01, 0xA0, 0xA1,  // EFF flag | id, len 2 | FD mark, BRS, data
      0x00, 0x00, 0x01, 0x23, 0x01, 0xA0,        // standard id, len 1, no flags byte
      0x9F, 0xFF, 0xFF, 0xFF, 0x00};             // EFF | 0x1FFFFFFF, len 0
  EXPECT_EQ(pack_all(frames, 7), expected);
  std::array<CanFrame, 8> back{};
  const auto n = unpack_cannelloni(expected.data(), expected.size(), back.data(), back.size());
  ASSERT_TRUE(n.has_value());
  ASSERT_EQ(*n, 3U);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(back[i], frames[i]) << "frame " << i;
  EXPECT_FALSE(back[1].brs);
}

TEST(CannelloniCodec, PackingStopsAtTheFirstFrameThatDoesNotFit) {
  std::vector<CanFrame> frames;
  for (std::uint32_t i = 0; i < 49; ++i) frames.push_back(make(0x08606400U + i, 64, true, true, true));
  std::vector<std::uint8_t> out(kCannelloniMaxDatagramBytes);
  std::size_t done = 0;
  std::vector<std::size_t> per_datagram;
  while (done < frames.size()) {
    const CannelloniPacked p =
        pack_cannelloni(frames.data() + done, frames.size() - done, 0, out.data(), out.size());
    EXPECT_LE(p.bytes, kCannelloniMaxDatagramBytes);
    EXPECT_EQ(p.bytes, kCannelloniHeaderBytes + p.frames * 70U);  // 4 + 1 + 1 + 64 bytes a frame
    std::array<CanFrame, 32> back{};
    const auto n = unpack_cannelloni(out.data(), p.bytes, back.data(), back.size());
    ASSERT_TRUE(n.has_value());
    for (std::size_t i = 0; i < *n; ++i) EXPECT_EQ(back[i], frames[done + i]);
    per_datagram.push_back(p.frames);
    done += p.frames;
  }
  // 1472 bytes hold 5 + 20 * 70: a camera transfer of 49 full frames takes three datagrams.
  EXPECT_EQ(per_datagram, (std::vector<std::size_t>{20, 20, 9}));
  try {
    pack_cannelloni(frames.data(), 1, 0, out.data(), 60);
    ADD_FAILURE() << "a frame larger than the datagram was packed";
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit in 60 bytes"), std::string::npos) << e.what();
  }
}

TEST(CannelloniCodec, BadDatagramsAreRefusedWholeWithTheReason) {
  const std::vector<std::uint8_t> good =
      pack_all({make(0x100, 8, false, true, false), make(0x101, 12, true, true, true)}, 1);
  {
    std::array<CanFrame, 8> out{};
    ASSERT_TRUE(unpack_cannelloni(good.data(), good.size(), out.data(), out.size()).has_value());
  }
  auto with = [&](std::size_t at, std::uint8_t value) {
    std::vector<std::uint8_t> d = good;
    d[at] = value;
    return d;
  };
  EXPECT_NE(refusal({0x02, 0x00, 0x00}).find("shorter than its 5-byte header"), std::string::npos);
  EXPECT_NE(refusal(with(0, 1)).find("version 1 (expected 2)"), std::string::npos);
  EXPECT_NE(refusal(with(1, 1)).find("op code 1 is not DATA"), std::string::npos);
  EXPECT_NE(refusal(with(4, 0)).find("announces no frames"), std::string::npos);
  EXPECT_NE(refusal(with(3, 1)).find("more than the 8"), std::string::npos);  // 258 frames
  EXPECT_NE(refusal(with(4, 3)).find("frame 3 of 3 is cut short"), std::string::npos);
  EXPECT_NE(refusal(with(4, 1)).find("bytes after its last frame"), std::string::npos);
  EXPECT_NE(refusal(with(5, 0xC0)).find("remote frame"), std::string::npos);  // EFF | RTR
  EXPECT_NE(refusal(with(5, 0xA0)).find("error frame"), std::string::npos);   // EFF | ERR
  EXPECT_NE(refusal(with(9, 9)).find("frame length 9 is not a valid classic"), std::string::npos);
  EXPECT_NE(refusal(with(5 + 13 + 4, 0x89)).find("frame length 9 is not a valid CAN FD"), std::string::npos);
  // A standard identifier above 11 bits (no EFF flag, bits 11..28 set).
  std::vector<std::uint8_t> wide = with(5, 0x00);
  wide[6] = 0x10;
  EXPECT_NE(refusal(wide).find("does not fit 11 bits"), std::string::npos);
  std::vector<std::uint8_t> cut = good;
  cut.resize(good.size() - 1);
  EXPECT_NE(refusal(cut).find("frame 2 of 2 is cut short (11 of its 12 data bytes)"), std::string::npos);
  cut.resize(5 + 13 + 5);  // the second frame's id and len, no flags byte
  EXPECT_NE(refusal(cut).find("flags byte is missing"), std::string::npos);
}

}  // namespace
}  // namespace cfn::transport
