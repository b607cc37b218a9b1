#include "transport/udp_multicast.hpp"

#include "transport/cannelloni.hpp"

#include <arpa/inet.h>
#include <net/if.h>
#include <netinet/in.h>
#include <netinet/udp.h>
#include <poll.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <string_view>
#include <msgpack.hpp>

namespace cfn::transport {
namespace {

constexpr std::uint32_t kLoopbackBe = 0x7F000001U;  // 127.0.0.1, host order

// UDP segmentation offload (Linux 4.18) and receive coalescing (5.0), from linux/udp.h, for C
// libraries whose netinet/udp.h predates them.
#ifndef UDP_SEGMENT
#define UDP_SEGMENT 103
#endif
#ifndef UDP_GRO
#define UDP_GRO 104
#endif
// The kernel's limit on the segments of one send (UDP_MAX_SEGMENTS, 64 before Linux 6.9).
constexpr std::size_t kMaxSegments = 64;

std::string errno_text() { return std::strerror(errno); }

[[noreturn]] void fail(const UdpConfig& c, const std::string& what) {
  throw TransportError("udp://" + c.group + ":" + std::to_string(c.port) + ": " + what);
}

}  // namespace

UdpConfig parse_udp_spec(const std::string& spec) {
  UdpConfig c;
  std::string rest;
  if (spec == "udp" || spec == "udp://") return c;
  if (spec.rfind("udp://", 0) != 0) throw TransportError("bus spec '" + spec + "': expected udp://GROUP[:PORT]");
  rest = spec.substr(6);
  const std::size_t colon = rest.find(':');
  c.group = rest.substr(0, colon);
  if (colon != std::string::npos) {
    const std::string port = rest.substr(colon + 1);
    char* end = nullptr;
    errno = 0;
    const unsigned long p = std::strtoul(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || errno != 0 || p == 0 || p > 65535) {
      throw TransportError("bus spec '" + spec + "': port '" + port + "' is not in 1..65535");
    }
    c.port = static_cast<std::uint16_t>(p);
  }
  in_addr addr{};
  if (inet_pton(AF_INET, c.group.c_str(), &addr) != 1) {
    throw TransportError("bus spec '" + spec + "': group '" + c.group + "' is not an IPv4 address");
  }
  // Refusing non-multicast addresses guarantees we never unicast to some real host.
  if ((ntohl(addr.s_addr) >> 28) != 0xEU) {
    throw TransportError("bus spec '" + spec + "': group '" + c.group +
                         "' is not an IPv4 multicast address (224.0.0.0/4)");
  }
  return c;
}

namespace {

// A msgpack output stream over a caller's fixed buffer: no allocation per frame.
struct FixedWriter {
  std::uint8_t* out;
  std::size_t capacity;
  std::size_t size = 0;
  bool overflow = false;
  void write(const char* data, std::size_t n) {
    if (overflow || n > capacity - size) {
      overflow = true;
      return;
    }
    std::memcpy(out + size, data, n);
    size += n;
  }
};

template <std::size_t N>
void pack_key(msgpack::packer<FixedWriter>& pk, const char (&key)[N]) {
  pk.pack_str(static_cast<std::uint32_t>(N - 1));
  pk.pack_str_body(key, static_cast<std::uint32_t>(N - 1));
}

}  // namespace

std::size_t pack_python_can(const CanFrame& f, std::uint8_t* out, std::size_t capacity) {
  FixedWriter buffer{out, capacity};
  msgpack::packer<FixedWriter> pk(&buffer);
  pk.pack_map(11);  // same keys and order as python-can's pack_message
  pack_key(pk, "timestamp");
  pk.pack_double(0.0);
  pack_key(pk, "arbitration_id");
  pk.pack_uint32(f.id);
  pack_key(pk, "is_extended_id");
  pk.pack(f.extended);
  pack_key(pk, "is_remote_frame");
  pk.pack_false();
  pack_key(pk, "is_error_frame");
  pk.pack_false();
  pack_key(pk, "channel");
  pk.pack_nil();
  pack_key(pk, "dlc");
  pk.pack_uint8(f.len);
  pack_key(pk, "data");
  pk.pack_bin(f.len);
  pk.pack_bin_body(reinterpret_cast<const char*>(f.data.data()), f.len);
  pack_key(pk, "is_fd");
  pk.pack(f.fd);
  pack_key(pk, "bitrate_switch");
  pk.pack(f.fd && f.brs);
  pack_key(pk, "error_state_indicator");
  pk.pack_false();
  if (buffer.overflow) {
    throw TransportError("udp datagram: the frame does not fit in " + std::to_string(capacity) + " bytes");
  }
  return buffer.size;
}

std::vector<std::uint8_t> pack_python_can(const CanFrame& f) {
  std::array<std::uint8_t, kMaxDatagramBytes> buffer{};
  const std::size_t n = pack_python_can(f, buffer.data(), buffer.size());
  return std::vector<std::uint8_t>(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
}

std::optional<CanFrame> unpack_python_can(const std::uint8_t* data, std::size_t size, std::string* why) {
  auto reject = [why](const std::string& reason) -> std::optional<CanFrame> {
    if (why) *why = reason;
    return std::nullopt;
  };
  // Bounded decoding: msgpack containers announce their element counts up front and the
  // decoder reserves memory for them, so a short hostile datagram could ask for gigabytes.
  // The limits are python-can's frame map with room to spare (11 keys, 64 data bytes).
  if (size > kMaxDatagramBytes) {
    return reject("datagram of " + std::to_string(size) + " bytes (at most " +
                  std::to_string(kMaxDatagramBytes) + ")");
  }
  const msgpack::unpack_limit limit(/*array=*/16, /*map=*/32, /*str=*/64, /*bin=*/64, /*ext=*/16,
                                    /*depth=*/4);
  // One zone per thread, cleared per datagram: it keeps its first chunk, so decoding a frame
  // allocates nothing once warm.
  thread_local msgpack::zone zone;
  zone.clear();
  msgpack::object root;
  std::size_t used = 0;
  try {
    root = msgpack::unpack(zone, reinterpret_cast<const char*>(data), size, used, nullptr, nullptr, limit);
  } catch (const std::exception& e) {
    return reject(std::string("not msgpack: ") + e.what());
  }
  if (used != size) return reject("trailing bytes after the msgpack map");
  if (root.type != msgpack::type::MAP) return reject("datagram is not a msgpack map");
  CanFrame f;
  bool have_id = false, have_data = false, have_ext = false, have_fd = false;
  std::int64_t dlc = -1;
  try {
    for (std::uint32_t i = 0; i < root.via.map.size; ++i) {
      const msgpack::object& k = root.via.map.ptr[i].key;
      const msgpack::object& v = root.via.map.ptr[i].val;
      if (k.type != msgpack::type::STR) return reject("map key is not a string");
      const std::string_view key(k.via.str.ptr, k.via.str.size);
      if (key == "arbitration_id") {
        const std::uint64_t id = v.as<std::uint64_t>();
        if (id > proto::kCanExtIdMask) return reject("arbitration_id above 29 bits");
        f.id = static_cast<std::uint32_t>(id);
        have_id = true;
      } else if (key == "is_extended_id") {
        f.extended = v.as<bool>();
        have_ext = true;
      } else if (key == "is_fd") {
        f.fd = v.as<bool>();
        have_fd = true;
      } else if (key == "bitrate_switch") {
        f.brs = v.as<bool>();
      } else if (key == "is_remote_frame" || key == "is_error_frame") {
        if (v.as<bool>()) return reject(std::string(key) + " frames are not carried");
      } else if (key == "dlc") {
        dlc = v.as<std::int64_t>();
      } else if (key == "data") {
        if (v.type != msgpack::type::BIN) return reject("data is not bin");
        if (v.via.bin.size > f.data.size()) return reject("data longer than 64 bytes");
        std::memcpy(f.data.data(), v.via.bin.ptr, v.via.bin.size);
        f.len = static_cast<std::uint8_t>(v.via.bin.size);
        have_data = true;
      }
      // timestamp, channel, error_state_indicator: not needed on this side.
    }
  } catch (const msgpack::type_error&) {
    return reject("a field has the wrong msgpack type");
  }
  if (!have_id || !have_data || !have_ext || !have_fd) return reject("missing arbitration_id, data, is_extended_id or is_fd");
  if (dlc >= 0 && dlc != f.len) return reject("dlc does not match the data length");
  if (!f.fd) f.brs = false;
  try {
    validate_frame(f, "udp datagram");
  } catch (const TransportError& e) {
    return reject(e.what());
  }
  return f;
}

// The buffers of one sendmmsg and one recvmmsg call, allocated with the bus.
//
// python-can's format puts one frame in each datagram, and on loopback a step's round trip costs
// per datagram (docs/performance.md). So consecutive datagrams of one size (the frames of a
// multi-frame transfer, all but its last full) go to the kernel as one send with UDP
// segmentation (UDP_SEGMENT): it cuts them back into those same datagrams, but passes them
// through the stack as one. A receiver that asked for coalescing (UDP_GRO, as ours do) reads
// them back as one buffer and a cmsg naming the segment size; any other socket (python-can's, a
// capture) reads the datagrams one by one, as if each had been sent alone. The wire is the same.
struct UdpMulticastBus::Batches {
  static constexpr std::size_t kDatagrams = 32;
  static constexpr std::size_t kTxBytes = std::max(kMaxDatagramBytes, kCannelloniMaxDatagramBytes);
  // A receive buffer holds one datagram, or one coalesced run of them: up to UDP's 65 507 bytes.
  static constexpr std::size_t kRxBytes = 65536;
  // The most frames one received cannelloni datagram can hold (5 bytes each, none empty).
  static constexpr std::size_t kFramesPerDatagram = (kMaxReceivedDatagramBytes - kCannelloniHeaderBytes) / 5;
  std::array<std::array<std::uint8_t, kTxBytes>, kDatagrams> tx{};
  std::array<std::size_t, kDatagrams> tx_frames{};       // frames in each datagram
  std::array<std::size_t, kDatagrams> tx_send_frames{};  // frames in each send
  std::array<std::size_t, kDatagrams> tx_send_first{};   // each send's first datagram
  std::array<mmsghdr, kDatagrams> tx_msgs{};
  std::array<iovec, kDatagrams> tx_iov{};  // one per datagram; a send of a run takes several
  std::array<std::size_t, kDatagrams> tx_bytes{};  // bytes of each send
  std::array<std::array<char, CMSG_SPACE(sizeof(std::uint16_t))>, kDatagrams> tx_control{};
  std::vector<std::uint8_t> rx = std::vector<std::uint8_t>(kDatagrams * kRxBytes);
  std::array<sockaddr_in, kDatagrams> rx_from{};
  std::array<std::array<char, CMSG_SPACE(sizeof(in_pktinfo)) + CMSG_SPACE(sizeof(int))>, kDatagrams> rx_control{};
  std::array<mmsghdr, kDatagrams> rx_msgs{};
  std::array<iovec, kDatagrams> rx_iov{};
  std::size_t rx_next = 0;   // the next buffer of the last recvmmsg to look at
  std::size_t rx_count = 0;  // buffers filled by the last recvmmsg
  // The buffer being split into its datagrams: what is left of it, and the segment size.
  const std::uint8_t* rx_data = nullptr;
  std::size_t rx_left = 0;
  std::size_t rx_segment = 0;
  std::array<CanFrame, kFramesPerDatagram> rx_frames{};  // a cannelloni datagram's frames
  std::size_t rx_frame_next = 0;
  std::size_t rx_frame_count = 0;
  std::uint8_t* rx_buffer(std::size_t i) { return rx.data() + i * kRxBytes; }
};

UdpMulticastBus::UdpMulticastBus(const UdpConfig& config)
    : config_(config),
      spec_("udp://" + config_.group + ":" + std::to_string(config_.port) +
            (config_.format == UdpFormat::Cannelloni ? "?format=cannelloni" : "")),
      batches_(std::make_unique<Batches>()) {
  in_addr group{};
  if (inet_pton(AF_INET, config_.group.c_str(), &group) != 1) fail(config_, "group is not an IPv4 address");
  group_be_ = group.s_addr;
  const in_addr loopback{htonl(kLoopbackBe)};

  rx_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (rx_fd_ < 0) fail(config_, "socket(): " + errno_text());
  // A step of the receive socket's set-up failed: errno read before the close, then the error.
  const auto rx_failed = [&](const std::string& what, const std::string& hint = "") {
    const std::string e = errno_text();
    ::close(rx_fd_);
    fail(config_, what + ": " + e + hint);
  };
  const int one = 1;
  if (setsockopt(rx_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) rx_failed("SO_REUSEADDR");
  sockaddr_in bind_addr{};
  bind_addr.sin_family = AF_INET;
  bind_addr.sin_port = htons(config_.port);
  // Bound to the group's address, not INADDR_ANY (python-can's choice): peers still share the
  // port (SO_REUSEADDR on every receive socket), and a send socket bound to 127.0.0.1 on the
  // same port, which has no SO_REUSEADDR, no longer conflicts (docs/protocol.md, "Ports").
  bind_addr.sin_addr = group;
  ip_mreq membership{};
  membership.imr_multiaddr = group;
  membership.imr_interface = loopback;
  loopback_index_ = static_cast<int>(if_nametoindex("lo"));
  if (loopback_index_ == 0) {
    ::close(rx_fd_);
    fail(config_, "no loopback interface 'lo'");
  }
  // Bound to the group's address (below), the socket already hears only that group. Linux
  // would deliver to a socket bound to INADDR_ANY every group any socket of the host joined on
  // that port (IP_MULTICAST_ALL defaults to 1); off, only our own membership counts, whatever
  // the bind. The destination check in receive() stays as a last line (and counts what it drops).
  const int zero = 0;
  if (setsockopt(rx_fd_, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero) != 0) rx_failed("IP_MULTICAST_ALL");
  if (setsockopt(rx_fd_, IPPROTO_IP, IP_PKTINFO, &one, sizeof one) != 0) rx_failed("IP_PKTINFO");
  // Runs of datagrams sent with UDP_SEGMENT are read as one buffer (next_buffered() splits it).
  // A kernel without UDP_GRO delivers them one by one, which reads the same.
  (void)setsockopt(rx_fd_, IPPROTO_UDP, UDP_GRO, &one, sizeof one);
  if (::bind(rx_fd_, reinterpret_cast<sockaddr*>(&bind_addr), sizeof bind_addr) != 0) {
    // Every bus's receive socket sets SO_REUSEADDR, so a conflict is a socket without it bound
    // to the port on all addresses or on the group's (docs/protocol.md, "Ports").
    rx_failed("binding " + config_.group + ":" + std::to_string(config_.port),
              errno == EADDRINUSE ? " (a socket without SO_REUSEADDR holds the port; see docs/protocol.md)" : "");
  }
  if (setsockopt(rx_fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &membership, sizeof membership) != 0)
    rx_failed("joining the group on 127.0.0.1", " (is multicast enabled on lo? see docs/protocol.md)");

  tx_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  const unsigned char ttl = 0;   // never leave the host
  const unsigned char loop = 1;  // other processes on this host must hear us
  sockaddr_in tx_addr{};
  tx_addr.sin_family = AF_INET;
  tx_addr.sin_port = 0;
  tx_addr.sin_addr = loopback;
  socklen_t len = sizeof tx_addr;
  if (tx_fd_ < 0 || setsockopt(tx_fd_, IPPROTO_IP, IP_MULTICAST_IF, &loopback, sizeof loopback) != 0 ||
      setsockopt(tx_fd_, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0 ||
      setsockopt(tx_fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0 ||
      ::bind(tx_fd_, reinterpret_cast<sockaddr*>(&tx_addr), sizeof tx_addr) != 0 ||
      getsockname(tx_fd_, reinterpret_cast<sockaddr*>(&tx_addr), &len) != 0) {
    const std::string e = errno_text();
    if (tx_fd_ >= 0) ::close(tx_fd_);
    ::close(rx_fd_);
    fail(config_, "setting up the loopback sender: " + e);
  }
  tx_port_be_ = tx_addr.sin_port;
  // Segmentation is asked per send (a cmsg); a kernel that knows the option answers this.
  std::uint16_t segment = 0;
  socklen_t segment_len = sizeof segment;
  segmentation_ = getsockopt(tx_fd_, IPPROTO_UDP, UDP_SEGMENT, &segment, &segment_len) == 0;
}

UdpMulticastBus::~UdpMulticastBus() {
  ::close(tx_fd_);
  ::close(rx_fd_);
}

std::string UdpMulticastBus::spec() const { return spec_; }

void UdpMulticastBus::send(const CanFrame& frame) { send_batch(&frame, 1); }

void UdpMulticastBus::send_batch(const CanFrame* frames, std::size_t count) {
  // The frames before the first invalid one go out; then the invalid one is reported.
  std::size_t valid = 0;
  std::string invalid;
  for (; valid < count; ++valid) {
    try {
      validate_frame(frames[valid], spec_);
    } catch (const TransportError& e) {
      invalid = e.what();
      break;
    }
  }
  Batches& b = *batches_;
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(config_.port);
  to.sin_addr.s_addr = group_be_;  // always the multicast group, never a unicast address
  std::size_t done = 0;
  while (done < valid) {
    // Up to kDatagrams datagrams: one per frame, or as many frames to one as fit (cannelloni).
    std::size_t n = 0;
    for (; n < Batches::kDatagrams && done < valid; ++n) {
      std::size_t size = 0;
      if (config_.format == UdpFormat::Cannelloni) {
        const CannelloniPacked p =
            pack_cannelloni(frames + done, valid - done, tx_seq_++, b.tx[n].data(), kCannelloniMaxDatagramBytes);
        size = p.bytes;
        b.tx_frames[n] = p.frames;
      } else {
        size = pack_python_can(frames[done], b.tx[n].data(), b.tx[n].size());
        b.tx_frames[n] = 1;
      }
      done += b.tx_frames[n];
      b.tx_iov[n] = iovec{b.tx[n].data(), size};
    }
    std::size_t sends = plan_sends(0, n, to);
    std::size_t sent = 0;
    while (sent < sends) {
      const int r = ::sendmmsg(tx_fd_, b.tx_msgs.data() + sent, static_cast<unsigned>(sends - sent), 0);
      if (r < 0) {
        if (errno == EINTR) continue;
        if ((errno == EIO || errno == EINVAL) && b.tx_msgs[sent].msg_hdr.msg_controllen != 0) {
          // The kernel knows UDP_SEGMENT but will not segment on this route (a device without
          // checksum offload, an IPsec policy): the rest go out one datagram per send.
          segmentation_ = false;
          sends = plan_sends(b.tx_send_first[sent], n, to);
          sent = 0;
          continue;
        }
        fail(config_, "sendmmsg(): " + errno_text());
      }
      for (int i = 0; i < r; ++i) {
        const std::size_t k = sent + static_cast<std::size_t>(i);
        if (b.tx_msgs[k].msg_len != b.tx_bytes[k]) fail(config_, "sendmmsg(): a datagram went out short");
        stats_.sent += b.tx_send_frames[k];
      }
      sent += static_cast<std::size_t>(r);
    }
  }
  if (!invalid.empty()) throw TransportError(invalid);
}

// The sends of the packed datagrams [first, n), into tx_msgs; returns how many. A run of
// datagrams of one size, and one shorter after them, is one segmented send (the kernel cuts
// the payload every segment-size bytes, so only the last may be shorter); any other datagram
// is a send of its own. The order stays the frames' order.
std::size_t UdpMulticastBus::plan_sends(std::size_t first, std::size_t n, const sockaddr_in& to) {
  Batches& b = *batches_;
  std::size_t sends = 0;
  for (; first < n; ++sends) {
    std::size_t last = first + 1;
    const std::size_t segment = b.tx_iov[first].iov_len;
    if (segmentation_) {
      while (last < n && last - first < kMaxSegments && b.tx_iov[last].iov_len == segment) ++last;
      if (last < n && last - first < kMaxSegments && b.tx_iov[last].iov_len < segment) ++last;
    }
    mmsghdr& m = b.tx_msgs[sends];
    m = mmsghdr{};
    m.msg_hdr.msg_name = const_cast<sockaddr_in*>(&to);
    m.msg_hdr.msg_namelen = sizeof to;
    m.msg_hdr.msg_iov = &b.tx_iov[first];
    m.msg_hdr.msg_iovlen = last - first;
    b.tx_send_first[sends] = first;
    b.tx_send_frames[sends] = 0;
    b.tx_bytes[sends] = 0;
    for (std::size_t k = first; k < last; ++k) {
      b.tx_send_frames[sends] += b.tx_frames[k];
      b.tx_bytes[sends] += b.tx_iov[k].iov_len;
    }
    if (last - first > 1) {
      const auto size = static_cast<std::uint16_t>(segment);
      m.msg_hdr.msg_control = b.tx_control[sends].data();
      m.msg_hdr.msg_controllen = b.tx_control[sends].size();
      cmsghdr* c = CMSG_FIRSTHDR(&m.msg_hdr);
      c->cmsg_level = IPPROTO_UDP;
      c->cmsg_type = UDP_SEGMENT;
      c->cmsg_len = CMSG_LEN(sizeof size);
      std::memcpy(CMSG_DATA(c), &size, sizeof size);
    }
    first = last;
  }
  return sends;
}

// Hands out the next buffered frame for us, counting the datagrams that are not.
std::optional<CanFrame> UdpMulticastBus::next_buffered() {
  Batches& b = *batches_;
  for (;;) {
    if (b.rx_frame_next < b.rx_frame_count) {
      ++stats_.received;
      return b.rx_frames[b.rx_frame_next++];
    }
    if (b.rx_left == 0 && !next_received_buffer()) return std::nullopt;
    // The next datagram of the buffer: all of it, or one segment of a coalesced run.
    const std::uint8_t* data = b.rx_data;
    const std::size_t size = std::min(b.rx_left, b.rx_segment);
    b.rx_data += size;
    b.rx_left -= size;
    if (size > kMaxReceivedDatagramBytes) {
      ++stats_.dropped_malformed;  // longer than any datagram we read
    } else if (size > 0 && data[0] == kCannelloniVersion) {
      // A msgpack map never starts with 0x02, so the first byte tells the formats apart.
      if (const auto n = unpack_cannelloni(data, size, b.rx_frames.data(), b.rx_frames.size())) {
        b.rx_frame_count = *n;
        b.rx_frame_next = 0;
        continue;
      }
      ++stats_.dropped_malformed;
    } else if (auto frame = unpack_python_can(data, size)) {
      ++stats_.received;
      return frame;
    } else {
      ++stats_.dropped_malformed;
    }
  }
}

// Moves to the next received buffer whose datagrams are for us; false when none is left. A
// buffer refused whole (not local, another group, our own, cut short) counts each datagram in it.
bool UdpMulticastBus::next_received_buffer() {
  Batches& b = *batches_;
  while (b.rx_next < b.rx_count) {
    const std::size_t i = b.rx_next++;
    msghdr& msg = b.rx_msgs[i].msg_hdr;
    const std::size_t bytes = b.rx_msgs[i].msg_len;
    const sockaddr_in& from = b.rx_from[i];
    const std::uint32_t source = ntohl(from.sin_addr.s_addr);
    int arrived_on = -1;
    std::uint32_t sent_to_be = 0;  // the datagram's destination address (the group)
    std::size_t segment = bytes;   // a coalesced run's datagram size (UDP_GRO)
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == IPPROTO_IP && c->cmsg_type == IP_PKTINFO) {
        in_pktinfo info{};
        std::memcpy(&info, CMSG_DATA(c), sizeof info);
        arrived_on = info.ipi_ifindex;
        sent_to_be = info.ipi_addr.s_addr;
      } else if (c->cmsg_level == IPPROTO_UDP && c->cmsg_type == UDP_GRO) {
        int size = 0;
        std::memcpy(&size, CMSG_DATA(c), sizeof size);
        if (size > 0) segment = static_cast<std::size_t>(size);
      }
    }
    const std::size_t datagrams = bytes == 0 ? 1 : (bytes + segment - 1) / segment;
    // Local: arrived on loopback, from 127.0.0.0/8 or from 0.0.0.0 (what a sender that sets
    // no IP_MULTICAST_IF, like python-can, gets when the group's route on lo names no source
    // address, as in tests/transport/netns_run.sh).
    const bool local = arrived_on == loopback_index_ && ((source >> 24) == 127U || source == 0U);
    if (!local) {
      stats_.dropped_foreign += datagrams;
    } else if (sent_to_be != group_be_) {
      stats_.dropped_other_group += datagrams;
    } else if (from.sin_port == tx_port_be_ && source == kLoopbackBe) {
      stats_.dropped_own += datagrams;
    } else if ((msg.msg_flags & MSG_TRUNC) != 0) {
      stats_.dropped_malformed += datagrams;  // longer than the buffer: cannot be split
    } else if (bytes == 0) {
      ++stats_.dropped_malformed;  // an empty datagram is no frame
    } else {
      b.rx_data = b.rx_buffer(i);
      b.rx_left = bytes;
      b.rx_segment = segment;
      return true;
    }
  }
  return false;
}

// Reads what is waiting, up to kDatagrams buffers, without blocking; returns how many.
std::size_t UdpMulticastBus::read_batch() {
  Batches& b = *batches_;
  for (std::size_t i = 0; i < Batches::kDatagrams; ++i) {
    b.rx_iov[i] = iovec{b.rx_buffer(i), Batches::kRxBytes};
    b.rx_msgs[i] = mmsghdr{};
    msghdr& msg = b.rx_msgs[i].msg_hdr;
    msg.msg_name = &b.rx_from[i];
    msg.msg_namelen = sizeof b.rx_from[i];
    msg.msg_iov = &b.rx_iov[i];
    msg.msg_iovlen = 1;
    msg.msg_control = b.rx_control[i].data();
    msg.msg_controllen = b.rx_control[i].size();
  }
  const int n = ::recvmmsg(rx_fd_, b.rx_msgs.data(), static_cast<unsigned>(Batches::kDatagrams), MSG_DONTWAIT, nullptr);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
    fail(config_, "recvmmsg(): " + errno_text());
  }
  b.rx_next = 0;
  b.rx_count = static_cast<std::size_t>(n);
  return b.rx_count;
}

std::optional<CanFrame> UdpMulticastBus::receive(std::chrono::microseconds timeout) {
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + timeout;
  const auto spin_until = std::min(deadline, start + std::chrono::microseconds(config_.spin_us));
  for (;;) {
    if (auto frame = next_buffered()) return frame;
    if (std::chrono::steady_clock::now() < spin_until) {
      if (read_batch() == 0) ::sched_yield();
      continue;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    pollfd p{rx_fd_, POLLIN, 0};
    // Round up so a sub-millisecond timeout still polls once.
    const int wait_ms = left.count() < 0 ? 0 : static_cast<int>(left.count()) + 1;
    const int ready = ::poll(&p, 1, wait_ms);
    if (ready < 0 && errno != EINTR) fail(config_, "poll(): " + errno_text());
    if (ready > 0 && read_batch() > 0) {
      if (auto frame = next_buffered()) return frame;
      continue;  // something arrived but not for us: look again within the same deadline
    }
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
  }
}

bool only_loopback_interfaces(std::string* names) {
  struct if_nameindex* list = ::if_nameindex();
  if (list == nullptr) return false;
  bool ok = true;
  for (struct if_nameindex* i = list; i->if_index != 0; ++i) {
    if (names != nullptr) *names += std::string(i->if_name) + " ";
    ok = ok && std::string(i->if_name) == "lo";
  }
  ::if_freenameindex(list);
  return ok;
}

}  // namespace cfn::transport
