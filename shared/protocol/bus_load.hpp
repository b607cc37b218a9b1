// Bus-load budget of the SIL traffic on a real CAN FD bus, in integers (firmware rules).
//
// Frame time of one CAN FD frame with a 29-bit identifier and bit-rate switching, worst case:
//   arbitration phase, nominal rate: SOF 1, base ID 11, SRR 1, IDE 1, ID extension 18, RRS 1,
//     FDF 1, res 1, BRS 1                                                     = 36 bits
//   data phase, data rate: ESI 1, DLC 4, data 8*N, stuff count 4, CRC 17 (N <= 16) or 21,
//     fixed stuff bits 6 (CRC-17) or 7 (CRC-21: one before the stuff count, then one every
//     4 bits), CRC delimiter 1
//   end, nominal rate: ACK slot 1, ACK delimiter 1, EOF 7, IFS 3              = 12 bits
//   dynamic stuff bits (SOF .. end of data) at their worst case, one per 4 bits after the
//   first 5 equal bits: floor((L - 1) / 4) for L stuffed bits; those falling in the 36
//   arbitration bits (8) are timed at the nominal rate, the rest at the data rate.
// Units: bit times are counted in picoseconds so 1 Mbit/s and 8 Mbit/s divide exactly; loads in
// parts per million of bus time.
#pragma once

#include "shared/protocol/messages.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace cfn::proto {

struct BusTiming {
  std::uint32_t nominal_bps = 1'000'000;
  std::uint32_t data_bps = 8'000'000;
};

struct FrameBits {
  std::uint32_t nominal_bits = 0;  // sent at the nominal rate (incl. their stuff bits)
  std::uint32_t data_bits = 0;     // sent at the data rate (incl. their stuff bits)
};

// Worst-case bit counts of one CAN FD frame carrying `length` data bytes (a valid FD length).
FrameBits canfd_frame_bits(std::size_t length);
// Duration of that frame on the bus, picoseconds.
std::uint64_t frame_time_ps(std::size_t length, const BusTiming& timing);

struct MessageLoad {
  std::uint16_t subject_id = 0;
  const char* name = nullptr;
  std::uint16_t rate_hz = 0;
  std::uint32_t frames_per_transfer = 0;
  std::uint32_t wire_bytes_per_transfer = 0;  // frame data bytes incl. tail, CRC, padding
  std::uint64_t transfer_time_ps = 0;         // all frames of one transfer
  std::uint32_t load_ppm = 0;                 // share of bus time, parts per million
};

// Load of one catalog message published at its nominal rate on CAN FD (MTU 64).
MessageLoad message_load(const CatalogEntry& entry, const BusTiming& timing);

struct BusLoad {
  std::array<MessageLoad, kCatalogSize> messages{};
  std::uint32_t total_ppm = 0;
};
BusLoad bus_load(const BusTiming& timing = BusTiming{});

constexpr std::uint32_t kBusLoadBudgetPpm = 700'000;  // 70 %

}  // namespace cfn::proto
