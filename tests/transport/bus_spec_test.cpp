// Choosing a bus by its spec string, frame validation, and the python-can msgpack codec
// (without any socket: the network tests run separately inside a private namespace).
#include "transport/bus.hpp"
#include "transport/udp_multicast.hpp"

#include <gtest/gtest.h>

#include <msgpack.hpp>

#include <algorithm>
#include <array>
#include <set>
#include <vector>
#include <string>

namespace cfn::transport {
namespace {

void expect_error(const std::string& spec, const std::string& fragment) {
  try {
    open_bus(spec);
    ADD_FAILURE() << "no error for '" << spec << "'";
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(BusSpec, UnknownOrMalformedSpecsAreRejectedWithTheReason) {
  expect_error("carrier-pigeon:1", "unknown transport");
  expect_error("udp://10.0.0.1:43113", "not an IPv4 multicast address");
  expect_error("udp://239.74.163.2:0", "port '0'");
  expect_error("udp://239.74.163.2:70000", "port '70000'");
  expect_error("udp://not-an-ip", "not an IPv4 address");
  expect_error("udp://239.74.163.2:43113?spin_us=abc", "spin_us 'abc'");
  expect_error("udp://239.74.163.2:43113?spin_us=-5", "spin_us '-5'");
  expect_error("udp://239.74.163.2:43113?drop=0.1&spin_us=2000000", "spin_us '2000000'");
  expect_error("udp://239.74.163.2:43113?spin_us=0&spin=5", "unknown fault 'spin'");
  expect_error("udp://239.74.163.2:43113?format=msgpack", "format 'msgpack' is not python-can");
  expect_error("udp://239.74.163.2:43113?drop=0.1&format=", "format '' is not python-can");
}

TEST(BusSpec, UdpDefaultsAreTheGroupAndPortOfPythonCan) {
  const UdpConfig d = parse_udp_spec("udp");
  EXPECT_EQ(d.group, "239.74.163.2");
  EXPECT_EQ(d.port, 43113);
  const UdpConfig c = parse_udp_spec("udp://239.1.2.3:5000");
  EXPECT_EQ(c.group, "239.1.2.3");
  EXPECT_EQ(c.port, 5000);
}

TEST(FrameValidation, LengthsAndIdentifiersMustFitTheFrameKind) {
  CanFrame f;
  f.len = 9;  // FD lengths jump from 8 to 12
  EXPECT_THROW(validate_frame(f, "test"), TransportError);
  f.len = 12;
  EXPECT_NO_THROW(validate_frame(f, "test"));
  f.fd = false;
  EXPECT_THROW(validate_frame(f, "test"), TransportError);  // classic: at most 8
  f.len = 8;
  f.extended = false;
  f.id = 0x800;
  EXPECT_THROW(validate_frame(f, "test"), TransportError);  // 11 bits
  f.extended = true;
  f.id = 0x20000000;
  EXPECT_THROW(validate_frame(f, "test"), TransportError);  // 29 bits
}

TEST(PythonCanCodec, DatagramIsAMapWithExactlyPythonCansKeys) {
  CanFrame f;
  f.id = 0x1460820A;
  f.len = 12;
  for (std::uint8_t i = 0; i < 12; ++i) f.data[i] = i;
  const auto bytes = pack_python_can(f);
  msgpack::object_handle h = msgpack::unpack(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const msgpack::object& o = h.get();
  ASSERT_EQ(o.type, msgpack::type::MAP);
  std::set<std::string> keys;
  for (std::uint32_t i = 0; i < o.via.map.size; ++i) keys.insert(o.via.map.ptr[i].key.as<std::string>());
  const std::set<std::string> expected{"timestamp", "arbitration_id", "is_extended_id", "is_remote_frame",
                                       "is_error_frame", "channel", "dlc", "data", "is_fd",
                                       "bitrate_switch", "error_state_indicator"};
  EXPECT_EQ(keys, expected);
  const auto back = unpack_python_can(bytes.data(), bytes.size());
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(*back, f);
}

TEST(PythonCanCodec, PacksIntoAFixedBufferAndRefusesOneTooSmall) {
  CanFrame f;
  f.id = 0x1460820A;
  f.len = 64;
  const auto bytes = pack_python_can(f);
  std::array<std::uint8_t, kMaxDatagramBytes> buffer{};
  ASSERT_EQ(pack_python_can(f, buffer.data(), buffer.size()), bytes.size());
  EXPECT_TRUE(std::equal(bytes.begin(), bytes.end(), buffer.begin()));
  try {
    pack_python_can(f, buffer.data(), bytes.size() - 1);
    ADD_FAILURE() << "a datagram was written past its buffer";
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit"), std::string::npos) << e.what();
  }
}

TEST(PythonCanCodec, RejectsDatagramsThatAreNotDataFrames) {
  std::string why;
  const std::uint8_t junk[] = {0xC1};  // never-used msgpack byte
  EXPECT_FALSE(unpack_python_can(junk, 1, &why).has_value());
  EXPECT_FALSE(why.empty());
  msgpack::sbuffer buf;
  msgpack::packer<msgpack::sbuffer> pk(&buf);
  pk.pack_map(5);
  pk.pack(std::string("arbitration_id")); pk.pack(1);
  pk.pack(std::string("is_extended_id")); pk.pack(true);
  pk.pack(std::string("is_fd")); pk.pack(true);
  pk.pack(std::string("is_error_frame")); pk.pack(true);
  pk.pack(std::string("data")); pk.pack_bin(0);
  EXPECT_FALSE(unpack_python_can(reinterpret_cast<const std::uint8_t*>(buf.data()), buf.size(), &why).has_value());
  EXPECT_NE(why.find("is_error_frame"), std::string::npos) << why;
}

TEST(PythonCanCodec, HostileSizesAreRefusedBeforeAnyLargeAllocation) {
  // A map header that announces 2^32-1 entries (0xDF + count), then one huge bin header: an
  // unbounded decoder would reserve gigabytes for what follows in a 150-byte datagram.
  std::vector<std::uint8_t> hostile{0xDF, 0xFF, 0xFF, 0xFF, 0xFF};
  hostile.resize(150, 0xC6);
  std::string why;
  // Refused by the decoder's limit (msgpack's "map size overflow"), not by an allocation that
  // happened to fail (std::bad_alloc) or succeeded.
  EXPECT_FALSE(unpack_python_can(hostile.data(), hostile.size(), &why).has_value());
  EXPECT_NE(why.find("map size overflow"), std::string::npos) << why;
  const std::uint8_t big_bin[] = {0x81, 0xA4, 'd', 'a', 't', 'a', 0xC6, 0x7F, 0xFF, 0xFF, 0xFF};
  EXPECT_FALSE(unpack_python_can(big_bin, sizeof big_bin, &why).has_value());  // bytes missing
  const std::vector<std::uint8_t> oversized(kMaxDatagramBytes + 1, 0x00);
  EXPECT_FALSE(unpack_python_can(oversized.data(), oversized.size(), &why).has_value());
  EXPECT_NE(why.find("at most"), std::string::npos) << why;
}

TEST(PythonCanCodec, TrailingBytesAfterTheFrameAreRefused) {
  CanFrame f;
  f.id = 0x123;
  f.len = 8;
  auto bytes = pack_python_can(f);
  ASSERT_TRUE(unpack_python_can(bytes.data(), bytes.size()).has_value());
  bytes.push_back(0xC0);
  std::string why;
  EXPECT_FALSE(unpack_python_can(bytes.data(), bytes.size(), &why).has_value());
  EXPECT_NE(why.find("trailing"), std::string::npos) << why;
}

}  // namespace
}  // namespace cfn::transport
