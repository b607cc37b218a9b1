// candump log files (can-utils' compact format, as written by `candump -l` and read by
// canplayer, log2asc and python-can's can.LogReader), one frame per line:
//   (SSSSSSSSSS.UUUUUU) IFACE ID#DATA       classic CAN; ID is 3 hex digits (11-bit) or 8 (29-bit)
//   (SSSSSSSSSS.UUUUUU) IFACE ID##FDATA     CAN FD; F is the flags nibble (1 = BRS, 2 = ESI)
// DATA is upper-case hex, two digits per byte. Timestamps here are SIMULATED time (from the
// clock messages), so a recording of the same run is byte-identical. They are written from a
// fixed epoch-like base, kRecordingEpochUs (2023-11-14 22:13:20 UTC), because can-utils'
// converters take a time of 0 s for "no time" (log2asc then starts a new header on every frame
// of the first second); the simulated time stays exact: written = epoch + simulated, and the
// reader gives back timestamp - epoch (recordings of other tools, stamped with a later wall
// clock, read as time since that date; earlier stamps are passed through).
#pragma once

#include "transport/bus.hpp"

#include <cstdint>
#include <istream>
#include <optional>
#include <ostream>
#include <string>

namespace cfn::transport {

inline constexpr std::uint64_t kRecordingEpochUs = 1'700'000'000ULL * 1'000'000ULL;

struct LogRecord {
  std::uint64_t timestamp_us = 0;
  std::string interface_name;
  CanFrame frame;
};

// Thrown for a line that is not a valid candump record; the message names the file and line.
class CandumpError : public TransportError {
 public:
  using TransportError::TransportError;
};

std::string format_candump_line(const LogRecord& record);
// Parses one line; `where` (e.g. "run.log:12") prefixes the error message.
LogRecord parse_candump_line(const std::string& line, const std::string& where);

// No candump line is this long (64 data bytes make ~160 characters); longer ones are refused.
constexpr std::size_t kMaxCandumpLineBytes = 512;

class CandumpWriter {
 public:
  explicit CandumpWriter(std::ostream& out, std::string interface_name = "can0")
      : out_(out), interface_(std::move(interface_name)) {}
  // `simulated_us`: the run's simulated time; written as kRecordingEpochUs + simulated_us.
  void write(std::uint64_t simulated_us, const CanFrame& frame);
  std::uint64_t lines() const { return lines_; }

 private:
  std::ostream& out_;
  std::string interface_;
  std::string line_;  // the line being written, reused
  std::uint64_t lines_ = 0;
};

class CandumpReader {
 public:
  // `source_name` names the input in errors (a file path or "<stdin>").
  CandumpReader(std::istream& in, std::string source_name) : in_(in), source_(std::move(source_name)) {}
  // The next record, nullopt at the end; blank lines are skipped; anything else that does not
  // parse throws CandumpError naming source:line, and so do a last line without its newline
  // (a cut file) and a line over kMaxCandumpLineBytes.
  std::optional<LogRecord> next();
  // Records returned so far.
  std::uint64_t records() const { return records_; }
  // The file line of the record last returned (blank lines count, as in an editor).
  std::uint64_t line_number() const { return line_number_; }

 private:
  std::istream& in_;
  std::string source_;
  std::uint64_t line_number_ = 0;
  std::uint64_t records_ = 0;
};

}  // namespace cfn::transport
