// The byte format the reassembler fuzz target reads, shared with its seed-corpus generator.
//   byte 0          flags: bit 0 -> also run the segment/reassemble round-trip property on
//                   the remaining bytes taken as one payload
//   then records    [header: DLC code in bits 0..3, time step (x 1 ms) in bits 4..7]
//                   [CAN ID: 4 bytes little-endian] [data: dlc_to_length(code) bytes]
// Freestanding-friendly: no heap.
#pragma once

#include "shared/protocol/cyphal_can.hpp"

#include <cstddef>
#include <cstdint>

namespace cfn::proto::fuzz {

constexpr std::uint8_t kFlagRoundTrip = 0x01;

// Appends one frame record at `out` (capacity `cap`); returns bytes written or 0 if no room.
inline std::size_t write_record(const Frame& f, std::uint8_t time_step, std::uint8_t* out, std::size_t cap) {
  const std::size_t n = 5U + f.size;
  if (cap < n) return 0;
  out[0] = static_cast<std::uint8_t>((length_to_dlc(f.size) & 0x0FU) | (time_step << 4U));
  for (unsigned i = 0; i < 4; ++i) out[1 + i] = static_cast<std::uint8_t>(f.can_id >> (8U * i));
  for (std::size_t i = 0; i < f.size; ++i) out[5 + i] = f.data[i];
  return n;
}

}  // namespace cfn::proto::fuzz
