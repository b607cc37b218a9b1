// CAN frames packed several to a UDP datagram, in cannelloni's UDP format version 2 (the
// SocketCAN-over-Ethernet tunnel's data frame, doc/udp_format.md of mguentner/cannelloni):
//
//   header   version (1 byte, 2) | op code (1 byte, 0 = DATA) | sequence number (1 byte)
//            | frame count (2 bytes)
//   frames   can_id (4 bytes, <linux/can.h> encoding: bit 31 = extended, 30 = remote,
//            29 = error) | len (1 byte; bit 7 set = CAN FD, then a flags byte follows:
//            bit 0 = bit-rate switch, bit 1 = error state indicator) | data (len & 0x7F bytes)
//
// Everything is big-endian. The udp bus sends a lockstep step's frames this way with
// `?format=cannelloni` (docs/protocol.md): one datagram instead of one per frame, which is
// what a step's round trip over loopback costs (docs/performance.md).
#pragma once

#include "transport/bus.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace cfn::transport {

constexpr std::uint8_t kCannelloniVersion = 2;
constexpr std::uint8_t kCannelloniOpData = 0;
constexpr std::size_t kCannelloniHeaderBytes = 5;
// What we send per datagram: the UDP payload of one 1500-byte Ethernet frame, so a cannelloni
// receiver's buffer (sized for an Ethernet frame) takes every datagram whole.
constexpr std::size_t kCannelloniMaxDatagramBytes = 1472;

// The bytes `frame` takes inside a datagram (5 + data for classic, 6 + data for CAN FD).
std::size_t cannelloni_frame_bytes(const CanFrame& frame);

struct CannelloniPacked {
  std::size_t bytes = 0;   // datagram size written to `out`
  std::size_t frames = 0;  // frames[0..frames) are in it
};

// Packs as many of frames[0..count) as fit in `capacity` bytes (in order, at least one) into
// one datagram with sequence number `seq`. The frames must be valid (validate_frame); throws
// TransportError if even the first does not fit. Allocates nothing.
CannelloniPacked pack_cannelloni(const CanFrame* frames, std::size_t count, std::uint8_t seq,
                                 std::uint8_t* out, std::size_t capacity);

// Decodes a whole datagram into out[0..n) and returns n, or nullopt with `why` set. All or
// nothing: a datagram with any bad frame (remote or error frame, an identifier or length its
// kind cannot have, fewer bytes than its count announces, bytes after the last frame, or more
// frames than `capacity`) yields no frame at all.
std::optional<std::size_t> unpack_cannelloni(const std::uint8_t* data, std::size_t size, CanFrame* out,
                                             std::size_t capacity, std::string* why = nullptr);

}  // namespace cfn::transport
