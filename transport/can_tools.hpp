// Library behind `cfn can decode | record | load`: naming transfers from the catalog,
// recording a bus to a candump log stamped with simulated time, and the bus-load table.
#pragma once

#include "shared/protocol/bus_load.hpp"
#include "shared/protocol/messages.hpp"
#include "transport/bus.hpp"
#include "transport/candump.hpp"

#include <chrono>
#include <cstdint>
#include <istream>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

namespace cfn::transport {

// Reassembles every catalog subject from any source node.
class TransferDecoder {
 public:
  static constexpr std::uint32_t kTransferIdTimeoutUs = 1'000'000;  // simulated time
  TransferDecoder();
  ~TransferDecoder();

  struct Decoded {
    std::uint64_t timestamp_us = 0;           // of the transfer's first frame
    const proto::CatalogEntry* entry = nullptr;
    proto::Transfer transfer{};               // payload valid until the next feed()
  };
  // Offers one frame; a completed transfer on a catalog subject, else nullopt.
  std::optional<Decoded> feed(const CanFrame& frame, std::uint64_t timestamp_us);
  const proto::RxCounters& counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;  // the buffers are ~100 kB: keep them off the stack
};

// "0.002000 ClockTick subject=100 src=1 tid=0 step=1 time_us=2000"; payloads that fail to
// decode print "undecodable (N bytes)".
std::string describe_transfer(const TransferDecoder::Decoded& decoded);

struct DecodeSummary {
  std::uint64_t frames = 0;
  std::uint64_t transfers = 0;
  std::uint64_t undecodable = 0;
  proto::RxCounters rx{};
};
// Prints every transfer of a candump log, then one summary line starting with '#'.
// Throws CandumpError naming `source_name`:line for a bad line.
DecodeSummary decode_log(std::istream& in, const std::string& source_name, std::ostream& out);

struct RecordSummary {
  std::uint64_t frames = 0;
  std::uint64_t last_time_us = 0;
};
// Records frames from `bus` until `max_frames` were written or nothing arrived for
// `idle_timeout` (wall time). Each line is stamped with the simulated time of the latest
// ClockTick seen on the bus (0 before the first), so the log is deterministic.
RecordSummary record(Bus& bus, std::ostream& out, std::uint64_t max_frames,
                     std::chrono::microseconds idle_timeout,
                     const std::string& interface_name = "can0");

// The bus-load table: one row per message and the total against the 70 % budget.
void print_bus_load(std::ostream& out, const proto::BusTiming& timing = proto::BusTiming{});

}  // namespace cfn::transport
