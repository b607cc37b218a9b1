#include "transport/udp_multicast.hpp"

#include <arpa/inet.h>
#include <net/if.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <msgpack.hpp>

namespace cfn::transport {
namespace {

constexpr std::uint32_t kLoopbackBe = 0x7F000001U;  // 127.0.0.1, host order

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

std::vector<std::uint8_t> pack_python_can(const CanFrame& f) {
  msgpack::sbuffer buffer;
  msgpack::packer<msgpack::sbuffer> pk(&buffer);
  pk.pack_map(11);  // same keys and order as python-can's pack_message
  pk.pack(std::string("timestamp"));
  pk.pack_double(0.0);
  pk.pack(std::string("arbitration_id"));
  pk.pack_uint32(f.id);
  pk.pack(std::string("is_extended_id"));
  pk.pack(f.extended);
  pk.pack(std::string("is_remote_frame"));
  pk.pack_false();
  pk.pack(std::string("is_error_frame"));
  pk.pack_false();
  pk.pack(std::string("channel"));
  pk.pack_nil();
  pk.pack(std::string("dlc"));
  pk.pack_uint8(f.len);
  pk.pack(std::string("data"));
  pk.pack_bin(f.len);
  pk.pack_bin_body(reinterpret_cast<const char*>(f.data.data()), f.len);
  pk.pack(std::string("is_fd"));
  pk.pack(f.fd);
  pk.pack(std::string("bitrate_switch"));
  pk.pack(f.fd && f.brs);
  pk.pack(std::string("error_state_indicator"));
  pk.pack_false();
  return std::vector<std::uint8_t>(buffer.data(), buffer.data() + buffer.size());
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
  msgpack::object_handle handle;
  std::size_t used = 0;
  try {
    handle = msgpack::unpack(reinterpret_cast<const char*>(data), size, used, nullptr, nullptr, limit);
  } catch (const std::exception& e) {
    return reject(std::string("not msgpack: ") + e.what());
  }
  if (used != size) return reject("trailing bytes after the msgpack map");
  const msgpack::object& root = handle.get();
  if (root.type != msgpack::type::MAP) return reject("datagram is not a msgpack map");
  CanFrame f;
  bool have_id = false, have_data = false, have_ext = false, have_fd = false;
  std::int64_t dlc = -1;
  try {
    for (std::uint32_t i = 0; i < root.via.map.size; ++i) {
      const msgpack::object& k = root.via.map.ptr[i].key;
      const msgpack::object& v = root.via.map.ptr[i].val;
      if (k.type != msgpack::type::STR) return reject("map key is not a string");
      const std::string key = k.as<std::string>();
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
        if (v.as<bool>()) return reject(key + " frames are not carried");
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

UdpMulticastBus::UdpMulticastBus(const UdpConfig& config) : config_(config) {
  in_addr group{};
  if (inet_pton(AF_INET, config_.group.c_str(), &group) != 1) fail(config_, "group is not an IPv4 address");
  group_be_ = group.s_addr;
  const in_addr loopback{htonl(kLoopbackBe)};

  rx_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (rx_fd_ < 0) fail(config_, "socket(): " + errno_text());
  const int one = 1;
  if (setsockopt(rx_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) {
    ::close(rx_fd_);
    fail(config_, "SO_REUSEADDR: " + errno_text());
  }
  sockaddr_in bind_addr{};
  bind_addr.sin_family = AF_INET;
  bind_addr.sin_port = htons(config_.port);
  bind_addr.sin_addr.s_addr = htonl(INADDR_ANY);  // like python-can, so all peers share the port
  ip_mreq membership{};
  membership.imr_multiaddr = group;
  membership.imr_interface = loopback;
  loopback_index_ = static_cast<int>(if_nametoindex("lo"));
  if (loopback_index_ == 0) {
    ::close(rx_fd_);
    fail(config_, "no loopback interface 'lo'");
  }
  // Linux delivers to a socket bound to INADDR_ANY every group any socket of the host joined
  // on that port (IP_MULTICAST_ALL defaults to 1), so two races on different groups but one
  // port would hear each other. Off: only our own membership counts. The destination check in
  // receive() stays as a second line (and counts what it drops).
  const int zero = 0;
  if (setsockopt(rx_fd_, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero) != 0) {
    const std::string e = errno_text();
    ::close(rx_fd_);
    fail(config_, "IP_MULTICAST_ALL: " + e);
  }
  if (setsockopt(rx_fd_, IPPROTO_IP, IP_PKTINFO, &one, sizeof one) != 0 ||
      ::bind(rx_fd_, reinterpret_cast<sockaddr*>(&bind_addr), sizeof bind_addr) != 0 ||
      setsockopt(rx_fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &membership, sizeof membership) != 0) {
    const std::string e = errno_text();
    ::close(rx_fd_);
    fail(config_, "joining the group on 127.0.0.1: " + e +
                      " (is multicast enabled on lo? see docs/protocol.md)");
  }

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
}

UdpMulticastBus::~UdpMulticastBus() {
  ::close(tx_fd_);
  ::close(rx_fd_);
}

std::string UdpMulticastBus::spec() const {
  return "udp://" + config_.group + ":" + std::to_string(config_.port);
}

void UdpMulticastBus::send(const CanFrame& frame) {
  validate_frame(frame, spec());
  const std::vector<std::uint8_t> datagram = pack_python_can(frame);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(config_.port);
  to.sin_addr.s_addr = group_be_;  // always the multicast group, never a unicast address
  const ssize_t n = ::sendto(tx_fd_, datagram.data(), datagram.size(), 0,
                             reinterpret_cast<const sockaddr*>(&to), sizeof to);
  if (n != static_cast<ssize_t>(datagram.size())) fail(config_, "sendto(): " + errno_text());
  ++stats_.sent;
}

std::optional<CanFrame> UdpMulticastBus::receive(std::chrono::microseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::array<std::uint8_t, 2048> buffer{};
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    pollfd p{rx_fd_, POLLIN, 0};
    // Round up so a sub-millisecond timeout still polls once.
    const int wait_ms = left.count() < 0 ? 0 : static_cast<int>(left.count()) + 1;
    const int ready = ::poll(&p, 1, wait_ms);
    if (ready < 0 && errno != EINTR) fail(config_, "poll(): " + errno_text());
    if (ready > 0) {
      sockaddr_in from{};
      std::array<char, CMSG_SPACE(sizeof(in_pktinfo))> control{};
      iovec iov{buffer.data(), buffer.size()};
      msghdr msg{};
      msg.msg_name = &from;
      msg.msg_namelen = sizeof from;
      msg.msg_iov = &iov;
      msg.msg_iovlen = 1;
      msg.msg_control = control.data();
      msg.msg_controllen = control.size();
      const ssize_t n = ::recvmsg(rx_fd_, &msg, MSG_DONTWAIT);
      if (n >= 0) {
        const std::uint32_t source = ntohl(from.sin_addr.s_addr);
        int arrived_on = -1;
        std::uint32_t sent_to_be = 0;  // the datagram's destination address (the group)
        for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
          if (c->cmsg_level == IPPROTO_IP && c->cmsg_type == IP_PKTINFO) {
            in_pktinfo info{};
            std::memcpy(&info, CMSG_DATA(c), sizeof info);
            arrived_on = info.ipi_ifindex;
            sent_to_be = info.ipi_addr.s_addr;
          }
        }
        // Local: arrived on loopback, from 127.0.0.0/8 or from 0.0.0.0 (what a sender that
        // sets no IP_MULTICAST_IF, like python-can, gets when the group's route on lo names no
        // source address, as in tests/transport/netns_run.sh).
        const bool local = arrived_on == loopback_index_ && ((source >> 24) == 127U || source == 0U);
        if (!local) {
          ++stats_.dropped_foreign;
        } else if (sent_to_be != group_be_) {
          ++stats_.dropped_other_group;
        } else if (from.sin_port == tx_port_be_ && source == kLoopbackBe) {
          ++stats_.dropped_own;
        } else if (auto frame = unpack_python_can(buffer.data(), static_cast<std::size_t>(n))) {
          ++stats_.received;
          return frame;
        } else {
          ++stats_.dropped_malformed;
        }
        continue;  // something arrived but not for us: look again within the same deadline
      }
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
