// CAN over UDP multicast, kept on the loopback interface, in one of two wire formats (the
// receiver reads both; `format` picks what is sent):
// - python-can (the default): python-can's `udp_multicast` format, one datagram per frame,
//   each a msgpack map with exactly python-can 4.x's keys
// (can/interfaces/udp_multicast/utils.py, pack_message):
//   timestamp (float64, seconds; we send 0.0: frames carry no wall time, receivers stamp them),
//   arbitration_id, is_extended_id, is_remote_frame, is_error_frame, channel (nil), dlc (data
//   length in bytes, as python-can counts it), data (bin), is_fd, bitrate_switch,
//   error_state_indicator.
// - cannelloni (`?format=cannelloni`): a batch of frames (one lockstep step) in as few
//   datagrams as fit 1472 bytes each, cannelloni's UDP format version 2 (transport/cannelloni.hpp).
//   A step's round trip costs about a third of the python-can format's (docs/performance.md);
//   python-can's udp_multicast bus cannot read it.
//
// Loopback only: the group is joined on 127.0.0.1, sent through 127.0.0.1 with TTL 0 and
// multicast loop on. Datagrams count as local only if they arrived on the loopback interface
// from 127.0.0.0/8 or 0.0.0.0 (the source a sender without IP_MULTICAST_IF, e.g. python-can,
// gets when the route of 224.0.0.0/4 on lo names no source); all others are dropped and counted.
// Own frames: each endpoint sends from its own socket bound to 127.0.0.1:<ephemeral>, and its
// receive socket drops datagrams from that address (counted as dropped_own), so an endpoint
// never sees its own frames while other processes (fc_sil, the host bridge, python-can, which
// sends from its bound port) see everything.
#pragma once

#include "transport/bus.hpp"

#include <netinet/in.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace cfn::transport {

enum class UdpFormat { PythonCan, Cannelloni };

struct UdpConfig {
  std::string group = "239.74.163.2";  // IPv4 multicast group (python-can's default v4 group)
  std::uint16_t port = 43113;
  // How long receive() keeps reading (yielding the core between reads) before it sleeps in
  // poll(). A lockstep peer usually answers within this, and on a virtual machine waking a
  // sleeping process costs ~100 us per frame: measured 0.42 -> 0.8 of in-process for the SIL
  // race (docs/performance.md). 0 sleeps at once (no busy CPU while idle).
  std::int64_t spin_us = 1000;
  UdpFormat format = UdpFormat::PythonCan;  // what send() and send_batch() put on the wire
};

// Parses "udp", "udp://", "udp://GROUP", "udp://GROUP:PORT"; throws TransportError.
UdpConfig parse_udp_spec(const std::string& spec);

// Largest python-can datagram decoded: a python-can FD frame packs to about 180 bytes.
constexpr std::size_t kMaxDatagramBytes = 512;
// Largest datagram read at all (a cannelloni datagram from another sender may exceed the 1472
// bytes we send); a longer one is cut by the kernel and counted as malformed.
constexpr std::size_t kMaxReceivedDatagramBytes = 2048;

// python-can msgpack encoding of one frame.
// The frame as python-can's udp_multicast datagram (a msgpack map), written into `out`
// without allocating; returns its size. Throws TransportError if `capacity` is too small
// (kMaxDatagramBytes always suffices).
std::size_t pack_python_can(const CanFrame& frame, std::uint8_t* out, std::size_t capacity);
std::vector<std::uint8_t> pack_python_can(const CanFrame& frame);
// Decodes one datagram; nullopt (with `why` set) if it is not a valid data frame. Bounded:
// datagrams over kMaxDatagramBytes, containers or strings beyond python-can's frame map and
// trailing bytes are refused before any large allocation.
std::optional<CanFrame> unpack_python_can(const std::uint8_t* data, std::size_t size,
                                          std::string* why = nullptr);

class UdpMulticastBus final : public Bus {
 public:
  explicit UdpMulticastBus(const UdpConfig& config);
  ~UdpMulticastBus() override;
  UdpMulticastBus(const UdpMulticastBus&) = delete;
  UdpMulticastBus& operator=(const UdpMulticastBus&) = delete;

  void send(const CanFrame& frame) override;
  // sendmmsg, 32 datagrams at a time: one per frame (python-can), or as many frames to a
  // datagram as fit (cannelloni). A run of datagrams of one size goes to the kernel as one
  // segmented send (UDP_SEGMENT) where the kernel has it: the same datagrams on the wire.
  void send_batch(const CanFrame* frames, std::size_t count) override;
  // Datagrams are read in batches (recvmmsg, up to 32 buffers per call, each one datagram or
  // one coalesced run of them, UDP_GRO) and their frames handed out one by one. BusStats' sent and received count frames; the dropped_* counters count datagrams.
  std::optional<CanFrame> receive(std::chrono::microseconds timeout) override;
  BusStats stats() const override { return stats_; }
  std::string spec() const override;

 private:
  UdpConfig config_;
  std::string spec_;  // "udp://GROUP:PORT", built once (frame errors name it)
  int rx_fd_ = -1;
  int tx_fd_ = -1;
  std::uint32_t group_be_ = 0;
  std::uint16_t tx_port_be_ = 0;
  std::uint8_t tx_seq_ = 0;       // cannelloni's sequence number, one per datagram
  bool segmentation_ = false;     // the kernel takes UDP_SEGMENT sends
  int loopback_index_ = 0;        // datagrams must arrive on this interface
  BusStats stats_;
  struct Batches;                  // the datagram buffers of sendmmsg and recvmmsg, allocated once
  std::unique_ptr<Batches> batches_;

  std::optional<CanFrame> next_buffered();
  bool next_received_buffer();
  std::size_t plan_sends(std::size_t first, std::size_t n, const sockaddr_in& to);
  std::size_t read_batch();
  std::size_t pack_datagrams(const CanFrame* frames, std::size_t count, std::size_t* packed_frames,
                             std::string* invalid);
};

// Network safety guard for tests and benchmarks of the udp bus: true when the only network
// interface is loopback, i.e. we run inside the private namespace of tests/transport/netns_run.sh.
// `names` (optional) receives every interface name, space-separated, for the refusal message.
bool only_loopback_interfaces(std::string* names = nullptr);

}  // namespace cfn::transport
