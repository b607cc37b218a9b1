#include "shared/protocol/bus_load.hpp"

namespace cfn::proto {
namespace {
constexpr std::uint32_t kArbitrationBits = 1 + 11 + 1 + 1 + 18 + 1 + 1 + 1 + 1;  // SOF .. BRS
constexpr std::uint32_t kEndBits = 1 + 1 + 7 + 3;                            // ACK .. IFS
constexpr std::uint32_t kEsiDlcBits = 1 + 4;
constexpr std::uint32_t kStuffCountBits = 4;
constexpr std::uint32_t kCrcDelimiterBits = 1;
constexpr std::uint64_t kPsPerSecond = 1'000'000'000'000ULL;

constexpr std::uint32_t worst_case_stuff_bits(std::uint32_t stuffed_bits) {
  return stuffed_bits == 0 ? 0 : (stuffed_bits - 1U) / 4U;
}
}  // namespace

FrameBits canfd_frame_bits(std::size_t length) {
  const std::uint32_t data = static_cast<std::uint32_t>(length) * 8U;
  const bool long_crc = length > 16;
  const std::uint32_t crc = long_crc ? 21U : 17U;
  const std::uint32_t fixed_stuff = long_crc ? 7U : 6U;
  const std::uint32_t stuffed_total = kArbitrationBits + kEsiDlcBits + data;
  const std::uint32_t stuff_arbitration = worst_case_stuff_bits(kArbitrationBits);
  const std::uint32_t stuff_data = worst_case_stuff_bits(stuffed_total) - stuff_arbitration;
  FrameBits bits;
  bits.nominal_bits = kArbitrationBits + stuff_arbitration + kEndBits;
  bits.data_bits = kEsiDlcBits + data + stuff_data + kStuffCountBits + crc + fixed_stuff +
                   kCrcDelimiterBits;
  return bits;
}

std::uint64_t frame_time_ps(std::size_t length, const BusTiming& timing) {
  const FrameBits bits = canfd_frame_bits(length);
  return std::uint64_t{bits.nominal_bits} * kPsPerSecond / timing.nominal_bps +
         std::uint64_t{bits.data_bits} * kPsPerSecond / timing.data_bps;
}

MessageLoad message_load(const CatalogEntry& entry, const BusTiming& timing) {
  MessageLoad load;
  load.subject_id = entry.subject_id;
  load.name = entry.name;
  load.rate_hz = entry.rate_hz;
  // Walk the real segmenter over a zero payload so the budget uses the frames actually sent.
  static constexpr std::array<std::uint8_t, kMaxPayloadSize> kZeros{};
  TransferSegmenter seg(MessageId{entry.priority, entry.subject_id, entry.publisher_node_id}, 0,
                        kZeros.data(), entry.payload_size, kCanFdMaxLength);
  Frame frame;
  while (seg.next(frame)) {
    ++load.frames_per_transfer;
    load.wire_bytes_per_transfer += frame.size;
    load.transfer_time_ps += frame_time_ps(frame.size, timing);
  }
  // ppm = time per second / 1 s * 1e6 = transfer_time_ps * rate / 1e6
  load.load_ppm = static_cast<std::uint32_t>(load.transfer_time_ps * entry.rate_hz / 1'000'000ULL);
  return load;
}

BusLoad bus_load(const BusTiming& timing) {
  BusLoad total;
  for (std::size_t i = 0; i < kCatalogSize; ++i) {
    total.messages[i] = message_load(catalog()[i], timing);
    total.total_ppm += total.messages[i].load_ppm;
  }
  return total;
}

}  // namespace cfn::proto
