#include "transport/socketcan.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace cfn::transport {

SocketCanBus::SocketCanBus(const std::string& interface_name) : interface_(interface_name) {
  if (interface_.empty() || interface_.size() >= IFNAMSIZ) {
    throw TransportError("socketcan:" + interface_ + ": interface name must be 1.." +
                         std::to_string(IFNAMSIZ - 1) + " characters");
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int e = errno;
    const std::string what = spec() + ": socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + std::strerror(e);
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) {
      throw SocketCanUnavailable(what + " (this kernel has no SocketCAN; see docs/protocol.md for vcan)");
    }
    throw TransportError(what);
  }
  const int one = 1;
  if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &one, sizeof one) != 0) {
    const std::string e = std::strerror(errno);
    ::close(fd_);
    throw TransportError(spec() + ": CAN_RAW_FD_FRAMES: " + e + " (set the interface mtu to 72)");
  }
  const unsigned index = if_nametoindex(interface_.c_str());
  if (index == 0) {
    ::close(fd_);
    throw TransportError(spec() + ": no such interface");
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const std::string e = std::strerror(errno);
    ::close(fd_);
    throw TransportError(spec() + ": bind: " + e);
  }
}

SocketCanBus::~SocketCanBus() { ::close(fd_); }

void SocketCanBus::send(const CanFrame& frame) {
  validate_frame(frame, spec());
  canfd_frame out{};
  out.can_id = frame.id | (frame.extended ? CAN_EFF_FLAG : 0U);
  out.len = frame.len;
  out.flags = frame.fd && frame.brs ? CANFD_BRS : 0;
  std::memcpy(out.data, frame.data.data(), frame.len);
  const std::size_t size = frame.fd ? CANFD_MTU : CAN_MTU;
  if (::write(fd_, &out, size) != static_cast<ssize_t>(size)) {
    throw TransportError(spec() + ": write: " + std::strerror(errno));
  }
  ++stats_.sent;
}

std::optional<CanFrame> SocketCanBus::receive(std::chrono::microseconds timeout) {
  pollfd p{fd_, POLLIN, 0};
  const int ms = static_cast<int>((timeout.count() + 999) / 1000);
  const int ready = ::poll(&p, 1, ms);
  if (ready < 0 && errno != EINTR) throw TransportError(spec() + ": poll: " + std::strerror(errno));
  if (ready <= 0) return std::nullopt;
  canfd_frame in{};
  const ssize_t n = ::read(fd_, &in, sizeof in);
  if (n != static_cast<ssize_t>(CANFD_MTU) && n != static_cast<ssize_t>(CAN_MTU)) {
    ++stats_.dropped_malformed;
    return std::nullopt;
  }
  if ((in.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) != 0U) {
    ++stats_.dropped_malformed;
    return std::nullopt;
  }
  CanFrame f;
  f.extended = (in.can_id & CAN_EFF_FLAG) != 0U;
  f.id = in.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  f.fd = n == static_cast<ssize_t>(CANFD_MTU);
  f.brs = f.fd && (in.flags & CANFD_BRS) != 0;
  f.len = in.len;
  std::memcpy(f.data.data(), in.data, in.len <= 64 ? in.len : 64);
  ++stats_.received;
  return f;
}

}  // namespace cfn::transport
