// The udp transport on loopback multicast. MUST run inside a private network namespace
// (tests/transport/netns_run.sh): the first check refuses to run where any interface other
// than loopback exists.
#include "transport/bus.hpp"
#include "transport/cannelloni.hpp"
#include "transport/udp_multicast.hpp"

#include <arpa/inet.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace cfn::transport {
namespace {

using namespace std::chrono_literals;

constexpr const char* kDefaultSpec = "udp://239.74.163.2:43113";

class UdpMulticast : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string interfaces;
    if (!cfn::transport::only_loopback_interfaces(&interfaces)) {  // netns_run.sh proof
      GTEST_FAIL() << "refusing to run: interfaces besides lo exist (" << interfaces
                   << "); run through tests/transport/netns_run.sh";
    }
  }
};

CanFrame frame(std::uint32_t id, std::uint8_t len) {
  CanFrame f;
  f.id = id;
  f.len = len;
  for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(id + i);
  return f;
}

// Sends one datagram to the group from `source` (an address on lo in this namespace).
void send_raw(const std::string& source, const std::uint8_t* data, std::size_t size) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in from{};
  from.sin_family = AF_INET;
  inet_pton(AF_INET, source.c_str(), &from.sin_addr);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&from), sizeof from), 0) << source;
  ASSERT_EQ(setsockopt(fd, IPPROTO_IP, IP_MULTICAST_IF, &from.sin_addr, sizeof from.sin_addr), 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(43113);
  inet_pton(AF_INET, "239.74.163.2", &to.sin_addr);
  ASSERT_EQ(::sendto(fd, data, size, 0, reinterpret_cast<sockaddr*>(&to), sizeof to), static_cast<ssize_t>(size));
  ::close(fd);
}

TEST_F(UdpMulticast, TwoEndpointsExchangeFramesAndNeverHearThemselves) {
  auto a = open_bus(kDefaultSpec);
  auto b = open_bus("udp");  // the default is the same group and port
  EXPECT_EQ(b->spec(), kDefaultSpec);
  const std::uint8_t lengths[] = {0, 8, 12, 64};
  for (std::uint8_t len : lengths) a->send(frame(0x08606401U + len, len));
  for (std::uint8_t len : lengths) {
    const auto got = b->receive(2'000'000us);
    ASSERT_TRUE(got.has_value()) << "length " << int{len};
    EXPECT_EQ(*got, frame(0x08606401U + len, len));
  }
  EXPECT_FALSE(a->receive(100'000us).has_value());
  EXPECT_EQ(a->stats().dropped_own, 4U);
  b->send(frame(0x123, 8));
  const auto back = a->receive(2'000'000us);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(*back, frame(0x123, 8));
}

// A batch longer than one sendmmsg / recvmmsg call (32 datagrams) arrives whole and in order;
// an invalid frame in a batch is refused by name after the frames before it went out.
TEST_F(UdpMulticast, BatchesArriveWholeAndInOrderAcrossSystemCallBatches) {
  auto a = open_bus(kDefaultSpec);
  auto b = open_bus(kDefaultSpec + std::string("?spin_us=0"));  // poll() at once
  std::vector<CanFrame> frames;
  for (std::uint32_t i = 0; i < 75; ++i) frames.push_back(frame(0x08606400U + i, static_cast<std::uint8_t>(i % 9)));
  a->send_batch(frames.data(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto got = b->receive(2'000'000us);
    ASSERT_TRUE(got.has_value()) << "frame " << i;
    EXPECT_EQ(*got, frames[i]) << "frame " << i;
  }
  EXPECT_EQ(a->stats().sent, 75U);
  EXPECT_EQ(b->stats().received, 75U);

  std::vector<CanFrame> with_bad{frame(0x100, 8), frame(0x101, 8), frame(0x102, 8)};
  with_bad[1].len = 9;  // not a CAN FD length
  try {
    a->send_batch(with_bad.data(), with_bad.size());
    ADD_FAILURE() << "an invalid frame in a batch was sent";
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("frame length 9"), std::string::npos) << e.what();
  }
  const auto first = b->receive(2'000'000us);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(*first, with_bad[0]);
  EXPECT_FALSE(b->receive(200'000us).has_value());  // nothing from or after the invalid one
}

TEST_F(UdpMulticast, OtherGroupsAndPortsAreSeparateBuses) {
  auto a = open_bus("udp://239.74.163.9:43200");
  auto b = open_bus("udp://239.74.163.9:43200");
  auto other = open_bus(kDefaultSpec);
  a->send(frame(0x42, 1));
  ASSERT_TRUE(b->receive(2'000'000us).has_value());
  EXPECT_FALSE(other->receive(100'000us).has_value());
}

TEST_F(UdpMulticast, ASenderThatDrewTheBusPortDoesNotKeepTheBusFromOpening) {
  // A send socket is bound to 127.0.0.1 on an ephemeral port without SO_REUSEADDR. When the
  // kernel draws a bus's port for it before that bus opens (several ports in one namespace;
  // seen once in CI), the bus must still open and carry frames.
  const int sender = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(sender, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(43400);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool bound = ::bind(sender, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  if (bound) {
    auto a = open_bus("udp://239.74.163.13:43400");
    auto b = open_bus("udp://239.74.163.13:43400");
    a->send(frame(0x61, 4));
    EXPECT_TRUE(b->receive(2'000'000us).has_value());
  }
  ::close(sender);
  ASSERT_TRUE(bound) << "binding the stand-in sender to 127.0.0.1:43400";
}

TEST_F(UdpMulticast, TwoGroupsOnOnePortDoNotHearEachOther) {
  // Two races in one namespace: different groups, the same port. With the kernel's default
  // IP_MULTICAST_ALL each would receive the other's datagrams.
  auto race_a = open_bus("udp://239.74.163.11:43300");
  auto race_a_peer = open_bus("udp://239.74.163.11:43300");
  auto race_b = open_bus("udp://239.74.163.12:43300");
  race_a->send(frame(0x51, 8));
  ASSERT_TRUE(race_a_peer->receive(2'000'000us).has_value());
  EXPECT_FALSE(race_b->receive(200'000us).has_value());
  race_b->send(frame(0x52, 8));
  EXPECT_FALSE(race_a_peer->receive(200'000us).has_value());
  EXPECT_EQ(race_b->stats().received, 0U);
}

TEST_F(UdpMulticast, DatagramsFromANonLocalSenderAreDroppedAndCounted) {
  auto rx = open_bus(kDefaultSpec);
  // A non-loopback address exists only inside this private namespace, on lo itself.
  ASSERT_EQ(std::system("ip addr add 10.213.0.1/32 dev lo"), 0);
  const auto datagram = pack_python_can(frame(0x77, 8));
  send_raw("10.213.0.1", datagram.data(), datagram.size());
  EXPECT_FALSE(rx->receive(200'000us).has_value());
  EXPECT_EQ(rx->stats().dropped_foreign, 1U);
  send_raw("127.0.0.1", datagram.data(), datagram.size());
  ASSERT_TRUE(rx->receive(2'000'000us).has_value());
  std::system("ip addr del 10.213.0.1/32 dev lo");
}

TEST_F(UdpMulticast, MalformedDatagramsAreDroppedAndCounted) {
  auto rx = open_bus(kDefaultSpec);
  const std::uint8_t junk[] = {0x93, 0x01, 0x02, 0x03};  // a msgpack array, not a map
  send_raw("127.0.0.1", junk, sizeof junk);
  EXPECT_FALSE(rx->receive(200'000us).has_value());
  EXPECT_EQ(rx->stats().dropped_malformed, 1U);
}

// Counts the datagrams sent to the default group and port within `wait` (a socket of its own
// joined on loopback, as any listener on the bus would be).
class DatagramCounter {
 public:
  DatagramCounter() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    const int one = 1;
    setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in at{};
    at.sin_family = AF_INET;
    at.sin_port = htons(43113);
    inet_pton(AF_INET, "239.74.163.2", &at.sin_addr);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&at), sizeof at), 0);
    ip_mreq m{};
    m.imr_multiaddr = at.sin_addr;
    inet_pton(AF_INET, "127.0.0.1", &m.imr_interface);
    EXPECT_EQ(setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof m), 0);
    timeval tv{0, 200'000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~DatagramCounter() { ::close(fd_); }
  // Every datagram that arrived, until 200 ms of silence. The socket does not ask for UDP_GRO,
  // as python-can's does not: it reads what is on the wire, one datagram at a time.
  std::vector<std::vector<std::uint8_t>> datagrams() {
    std::vector<std::vector<std::uint8_t>> out;
    std::array<std::uint8_t, 4096> buf{};
    for (;;) {
      const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
      if (n < 0) return out;
      out.emplace_back(buf.begin(), buf.begin() + n);
    }
  }
  std::vector<std::size_t> sizes() {
    std::vector<std::size_t> out;
    for (const auto& d : datagrams()) out.push_back(d.size());
    return out;
  }

 private:
  int fd_ = -1;
};

// python-can's format sends a run of datagrams of one size (and one shorter after it) as one
// segmented send (UDP_SEGMENT). On the wire they are the same datagrams, in the same order, as
// one send per frame: a socket without UDP_GRO (python-can's) reads each frame's own datagram.
// A bus reads the run back as one coalesced buffer and splits it; the sender's own datagrams
// are still dropped and counted one by one.
TEST_F(UdpMulticast, RunsOfEqualDatagramsGoOutSegmentedAndAreTheSameDatagramsOnTheWire) {
  auto a = open_bus(kDefaultSpec);
  auto b = open_bus(kDefaultSpec + std::string("?spin_us=0"));
  DatagramCounter wire;
  std::vector<CanFrame> frames;
  for (std::uint32_t i = 0; i < 49; ++i) frames.push_back(frame(0x10600000U + i, 64));  // a camera transfer
  frames.push_back(frame(0x10600100U, 20));                                                // its shorter last
  for (const std::uint8_t len : {16, 32, 8, 8}) frames.push_back(frame(0x10600200U + len, len));
  for (std::uint32_t i = 0; i < 70; ++i) frames.push_back(frame(0x10600300U + i, 12));  // past 64 segments
  a->send_batch(frames.data(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto got = b->receive(2'000'000us);
    ASSERT_TRUE(got.has_value()) << "frame " << i;
    EXPECT_EQ(*got, frames[i]) << "frame " << i;
  }
  EXPECT_FALSE(b->receive(100'000us).has_value());
  const BusStats rx = b->stats();
  EXPECT_EQ(rx.received, frames.size());
  EXPECT_EQ(rx.dropped_malformed + rx.dropped_foreign + rx.dropped_own + rx.dropped_other_group, 0U);
  EXPECT_EQ(a->stats().sent, frames.size());

  const auto datagrams = wire.datagrams();
  ASSERT_EQ(datagrams.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(datagrams[i], pack_python_can(frames[i])) << "datagram " << i;

  EXPECT_FALSE(a->receive(100'000us).has_value());  // its own frames, each counted
  EXPECT_EQ(a->stats().dropped_own, frames.size());
  EXPECT_EQ(a->stats().received, 0U);
}

// A run another sender segmented is split at its segment size by any bus; a malformed datagram
// inside it is dropped alone, and the frames around it arrive.
TEST_F(UdpMulticast, ASegmentedRunFromAnotherSenderIsSplitAndAMalformedDatagramInItDroppedAlone) {
  auto b = open_bus(kDefaultSpec + std::string("?spin_us=0"));
  const std::vector<std::uint8_t> first = pack_python_can(frame(0x300, 24)), last = pack_python_can(frame(0x302, 24));
  std::vector<std::uint8_t> run = first;
  run.insert(run.end(), first.size(), 0xC1);  // 0xC1: never used in msgpack
  run.insert(run.end(), last.begin(), last.end());
  const std::vector<std::uint8_t> tail = pack_python_can(frame(0x303, 8));  // shorter, ends the run
  run.insert(run.end(), tail.begin(), tail.end());

  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in from{};
  from.sin_family = AF_INET;
  inet_pton(AF_INET, "127.0.0.1", &from.sin_addr);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&from), sizeof from), 0);
  ASSERT_EQ(setsockopt(fd, IPPROTO_IP, IP_MULTICAST_IF, &from.sin_addr, sizeof from.sin_addr), 0);
  const int segment = static_cast<int>(first.size());
  ASSERT_EQ(setsockopt(fd, IPPROTO_UDP, 103 /* UDP_SEGMENT */, &segment, sizeof segment), 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(43113);
  inet_pton(AF_INET, "239.74.163.2", &to.sin_addr);
  ASSERT_EQ(::sendto(fd, run.data(), run.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to),
            static_cast<ssize_t>(run.size()));
  ::close(fd);

  for (const std::uint32_t id : {0x300U, 0x302U, 0x303U}) {
    const auto got = b->receive(2'000'000us);
    ASSERT_TRUE(got.has_value()) << std::hex << id;
    EXPECT_EQ(got->id, id);
  }
  EXPECT_FALSE(b->receive(100'000us).has_value());
  EXPECT_EQ(b->stats().received, 3U);
  EXPECT_EQ(b->stats().dropped_malformed, 1U);
}

// With ?format=cannelloni a batch goes out in as few datagrams as fit 1472 bytes each, and
// arrives whole and in order at a bus of either format (every bus reads both).
TEST_F(UdpMulticast, CannelloniBatchesGoOutInFewDatagramsAndEveryBusReadsThem) {
  const std::string spec = kDefaultSpec + std::string("?format=cannelloni");
  auto a = open_bus(spec);
  EXPECT_EQ(a->spec(), spec);
  auto b = open_bus(kDefaultSpec);
  auto c = open_bus(spec + "&spin_us=0");
  DatagramCounter counter;
  std::vector<CanFrame> frames;
  for (std::uint32_t i = 0; i < 75; ++i) frames.push_back(frame(0x08606400U + i, i % 2 ? 64 : 8));
  frames[2].fd = false;  // a classic frame among them
  frames[4].extended = false;
  frames[4].id = 0x7FF;
  a->send_batch(frames.data(), frames.size());
  for (auto* rx : {b.get(), c.get()}) {
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const auto got = rx->receive(2'000'000us);
      ASSERT_TRUE(got.has_value()) << "frame " << i;
      EXPECT_EQ(*got, frames[i]) << "frame " << i;
    }
    EXPECT_FALSE(rx->receive(100'000us).has_value());
    EXPECT_EQ(rx->stats().received, 75U);
  }
  EXPECT_EQ(a->stats().sent, 75U);
  // 37 frames of 70 bytes and 38 of 13 or 14: 3121 bytes of frames, in datagrams of at most 1472.
  const std::vector<std::size_t> sizes = counter.sizes();
  EXPECT_EQ(sizes.size(), 3U);
  for (std::size_t n : sizes) EXPECT_LE(n, kCannelloniMaxDatagramBytes);

  // A python-can sender reaches a cannelloni bus; an invalid frame ends a batch after the
  // frames before it went out.
  b->send(frame(0x55, 12));
  const auto from_b = c->receive(2'000'000us);
  ASSERT_TRUE(from_b.has_value());
  EXPECT_EQ(*from_b, frame(0x55, 12));
  std::vector<CanFrame> with_bad{frame(0x100, 8), frame(0x101, 8), frame(0x102, 8)};
  with_bad[1].len = 9;
  EXPECT_THROW(a->send_batch(with_bad.data(), with_bad.size()), TransportError);
  const auto first = c->receive(2'000'000us);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(*first, with_bad[0]);
  EXPECT_FALSE(c->receive(200'000us).has_value());
}

TEST_F(UdpMulticast, MalformedCannelloniDatagramsAreDroppedWholeAndCounted) {
  auto rx = open_bus(kDefaultSpec);
  std::array<std::uint8_t, 64> good{};
  const std::array<CanFrame, 2> two{frame(0x61, 8), frame(0x62, 8)};
  const CannelloniPacked p = pack_cannelloni(two.data(), two.size(), 0, good.data(), good.size());
  std::array<std::uint8_t, 64> bad = good;
  bad[4] = 3;  // announces a third frame that is not there: neither of the two is handed out
  send_raw("127.0.0.1", bad.data(), p.bytes);
  EXPECT_FALSE(rx->receive(200'000us).has_value());
  EXPECT_EQ(rx->stats().dropped_malformed, 1U);
  send_raw("127.0.0.1", good.data(), p.bytes);
  for (const CanFrame& f : two) {
    const auto got = rx->receive(2'000'000us);
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(*got, f);
  }
}

// Shared with python_can_peer.py.
constexpr std::uint32_t kReadyId = 0x1FFFFF00, kDoneId = 0x1FFFFF01;
constexpr std::uint32_t kCppBase = 0x10600000, kPyBase = 0x10700000;
// The last four follow a 64-byte frame: with it they are a run of four equal datagrams and a
// shorter one, which the bus sends segmented; python-can must read them as five datagrams.
constexpr std::array<std::uint8_t, 15> kLengths{0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64, 64, 64, 64, 12};

CanFrame pattern(std::uint32_t base, std::size_t i) {
  CanFrame f;
  f.id = base + static_cast<std::uint32_t>(i);
  f.len = kLengths[i];
  for (std::size_t j = 0; j < f.len; ++j) f.data[j] = static_cast<std::uint8_t>((i * 31 + j) & 0xFF);
  return f;
}

TEST_F(UdpMulticast, PythonCanUdpMulticastExchangesFramesBothWays) {
  auto bus = open_bus(kDefaultSpec);
  const std::string command = std::string("/usr/bin/python3 ") + CFN_TRANSPORT_TEST_DIR +
                              "/python_can_peer.py 239.74.163.2 43113 2>&1";
  FILE* python = popen(command.c_str(), "r");
  ASSERT_TRUE(python != nullptr);
  // Wait for python-can to announce itself, then send our pattern and one classic frame.
  bool ready = false;
  for (int i = 0; i < 200 && !ready; ++i) {
    const auto f = bus->receive(100'000us);
    ready = f && f->id == kReadyId;
  }
  std::string output;
  std::array<char, 512> line{};
  auto collect = [&] {
    while (std::fgets(line.data(), line.size(), python) != nullptr) output += line.data();
    return pclose(python);
  };
  if (!ready) {
    collect();
    FAIL() << "python-can never sent READY:\n" << output;
  }
  std::vector<CanFrame> ours;
  for (std::size_t i = 0; i < kLengths.size(); ++i) ours.push_back(pattern(kCppBase, i));
  bus->send_batch(ours.data(), ours.size());
  CanFrame classic;
  classic.id = 0x123;
  classic.extended = false;
  classic.fd = false;
  classic.brs = false;
  classic.len = 3;
  classic.data = {0x11, 0x22, 0x33};
  bus->send(classic);
  std::size_t got = 0;
  bool done = false;
  for (int i = 0; i < 400 && !done; ++i) {
    const auto f = bus->receive(50'000us);
    if (!f || f->id == kReadyId) continue;
    if (f->id == kDoneId) {
      done = true;
      continue;
    }
    ASSERT_LT(got, kLengths.size());
    EXPECT_EQ(*f, pattern(kPyBase, got)) << "python frame " << got;
    ++got;
  }
  const int status = collect();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << output;
  EXPECT_TRUE(done) << output;
  EXPECT_EQ(got, kLengths.size()) << output;
  std::printf("%s", output.c_str());
}

}  // namespace
}  // namespace cfn::transport
