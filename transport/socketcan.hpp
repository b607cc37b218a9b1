// Linux SocketCAN (AF_CAN, CAN_RAW with CAN_RAW_FD_FRAMES) for vcan0 / can0.
// Set-up of a virtual bus (root): ip link add dev vcan0 type vcan; ip link set vcan0 mtu 72;
// ip link set up vcan0. Kernels without CAN fail socket() with EAFNOSUPPORT, reported as a
// SocketCanUnavailable error so tests can skip with that reason.
#pragma once

#include "transport/bus.hpp"

#include <string>

namespace cfn::transport {

// The kernel has no SocketCAN (socket(AF_CAN) failed with EAFNOSUPPORT or similar).
class SocketCanUnavailable : public TransportError {
 public:
  using TransportError::TransportError;
};

class SocketCanBus final : public Bus {
 public:
  explicit SocketCanBus(const std::string& interface_name);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  void send(const CanFrame& frame) override;
  std::optional<CanFrame> receive(std::chrono::microseconds timeout) override;
  BusStats stats() const override { return stats_; }
  std::string spec() const override { return "socketcan:" + interface_; }

 private:
  std::string interface_;
  int fd_ = -1;
  BusStats stats_;
};

}  // namespace cfn::transport
