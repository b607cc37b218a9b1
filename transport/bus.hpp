// Host-side CAN buses for the SIL: one small interface, chosen by a string.
//
//   udp://239.74.163.2:43113  (default "udp") python-can udp_multicast wire format on loopback
//                             [?format=cannelloni: several frames per datagram; &spin_us=N]
//   socketcan:vcan0           Linux SocketCAN, CAN FD frames
//   mem:<name>[?seed=..&drop=..&duplicate=..&reorder=..&flip=..&delay=..&delay_frames=..]
//                             in-process hub shared by all endpoints of <name> in this process
//
// Units: receive timeouts are wall-clock microseconds (the only wall time in the project: how
// long to wait for a peer process); frame content never carries wall time.
#pragma once

#include "shared/protocol/cyphal_can.hpp"

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace cfn::transport {

// Every transport error: names the bus spec or file and what is wrong.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CanFrame {
  std::uint32_t id = 0;         // 29-bit when extended, else 11-bit
  std::uint8_t len = 0;         // data bytes (a valid CAN FD length when fd)
  bool fd = true;               // CAN FD frame
  bool extended = true;         // 29-bit identifier
  bool brs = true;              // bit-rate switch (CAN FD only)
  std::array<std::uint8_t, 64> data{};
};

bool operator==(const CanFrame& a, const CanFrame& b);
inline bool operator!=(const CanFrame& a, const CanFrame& b) { return !(a == b); }

// Conversions to and from the freestanding protocol frame (always extended, CAN FD).
CanFrame from_protocol(const proto::Frame& frame);
// Throws TransportError for a standard-ID, classic-with-more-than-8 or invalid-length frame.
proto::Frame to_protocol(const CanFrame& frame);

struct BusStats {
  std::uint64_t sent = 0;
  std::uint64_t received = 0;
  std::uint64_t dropped_own = 0;        // our own frames looped back (udp)
  std::uint64_t dropped_foreign = 0;    // datagrams from a non-local sender (udp)
  std::uint64_t dropped_other_group = 0;  // datagrams sent to another multicast group (udp)
  std::uint64_t dropped_malformed = 0;  // undecodable datagrams or frames
};

class Bus {
 public:
  virtual ~Bus();
  // Sends one frame; throws TransportError when the frame is invalid or the OS refuses.
  virtual void send(const CanFrame& frame) = 0;
  // Sends frames[0..count) in order, as `count` calls of send() would (the default); a bus
  // that can hand several frames to the OS in one call (udp: sendmmsg) does so. On an error
  // the frames before the failing one have been sent.
  virtual void send_batch(const CanFrame* frames, std::size_t count);
  // The next frame from another endpoint, or nullopt after `timeout` without one.
  virtual std::optional<CanFrame> receive(std::chrono::microseconds timeout) = 0;
  virtual BusStats stats() const = 0;
  // The spec this bus was opened with, normalised (e.g. "udp://239.74.163.2:43113").
  virtual std::string spec() const = 0;
};

// Opens a bus from its spec; throws TransportError naming the spec and the problem.
std::unique_ptr<Bus> open_bus(const std::string& spec);

// Checks a frame before sending: length valid for its kind, ID fits its width.
void validate_frame(const CanFrame& frame, const std::string& where);

}  // namespace cfn::transport
