#include "transport/candump.hpp"

#include <cctype>
#include <cstdio>

namespace cfn::transport {
namespace {

constexpr std::uint8_t kFlagBrs = 0x1;
constexpr std::uint8_t kFlagEsi = 0x2;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

[[noreturn]] void bad(const std::string& where, const std::string& what, const std::string& line) {
  throw CandumpError(where + ": " + what + " in '" + line + "'");
}

}  // namespace

namespace {

constexpr char kHex[] = "0123456789ABCDEF";

// Appends v in `base` (10 or 16, upper-case), zero-padded to at least `width` digits: printf's
// %0*llu and %0*X. Inlined with a constant base, the division is a multiplication.
inline __attribute__((always_inline)) void append_digits(std::string& out, std::uint64_t v, unsigned base,
                                                    std::size_t width) {
  char digits[20];  // 2^64 has 20 decimal digits; our widths are at most 10
  std::size_t n = 0;
  do {
    digits[n++] = kHex[v % base];
    v /= base;
  } while (v != 0U);
  for (; n < width && n < sizeof digits; ++n) digits[n] = '0';
  while (n > 0) out += digits[--n];
}

// One record in candump -l's format, appended without its newline. Written by hand, not by
// snprintf into a growing string: the SIL host records every frame it sends and receives
// (about 5 000 a simulated second with the camera), on the lockstep's path.
void append_candump_line(std::string& out, std::uint64_t timestamp_us, const std::string& interface_name,
                         const CanFrame& frame) {
  out += '(';
  append_digits(out, timestamp_us / 1'000'000U, 10, 10);
  out += '.';
  append_digits(out, timestamp_us % 1'000'000U, 10, 6);
  out += ") ";
  out += interface_name;
  out += ' ';
  append_digits(out, frame.id, 16, frame.extended ? 8 : 3);
  if (frame.fd) {
    out += "##";
    out += kHex[frame.brs ? kFlagBrs : 0];
  } else {
    out += '#';
  }
  const std::size_t at = out.size();
  out.resize(at + 2U * frame.len);
  for (std::size_t i = 0; i < frame.len; ++i) {
    out[at + 2 * i] = kHex[frame.data[i] >> 4U];
    out[at + 2 * i + 1] = kHex[frame.data[i] & 0xFU];
  }
}

}  // namespace

std::string format_candump_line(const LogRecord& r) {
  std::string line;
  append_candump_line(line, r.timestamp_us, r.interface_name, r.frame);
  return line;
}

LogRecord parse_candump_line(const std::string& line, const std::string& where) {
  LogRecord r;
  // (seconds.micro)
  if (line.empty() || line[0] != '(') bad(where, "expected '(' starting the timestamp", line);
  const std::size_t close = line.find(')');
  const std::size_t dot = line.find('.');
  if (close == std::string::npos || dot == std::string::npos || dot > close) {
    bad(where, "timestamp is not (seconds.microseconds)", line);
  }
  const std::string sec = line.substr(1, dot - 1), usec = line.substr(dot + 1, close - dot - 1);
  if (sec.empty() || usec.size() != 6) bad(where, "timestamp needs 6 microsecond digits", line);
  std::uint64_t s = 0, u = 0;
  for (char c : sec) {
    if (!std::isdigit(static_cast<unsigned char>(c)) || s > 1'000'000'000'000ULL) bad(where, "bad timestamp seconds", line);
    s = s * 10U + static_cast<std::uint64_t>(c - '0');
  }
  for (char c : usec) {
    if (!std::isdigit(static_cast<unsigned char>(c))) bad(where, "bad timestamp microseconds", line);
    u = u * 10U + static_cast<std::uint64_t>(c - '0');
  }
  r.timestamp_us = s * 1'000'000U + u;
  // interface
  std::size_t pos = close + 1;
  if (pos >= line.size() || line[pos] != ' ') bad(where, "expected a space after the timestamp", line);
  ++pos;
  const std::size_t space = line.find(' ', pos);
  if (space == std::string::npos || space == pos) bad(where, "missing interface name", line);
  r.interface_name = line.substr(pos, space - pos);
  pos = space + 1;
  // ID#...
  const std::size_t hash = line.find('#', pos);
  if (hash == std::string::npos) bad(where, "missing '#' after the CAN ID", line);
  const std::string id = line.substr(pos, hash - pos);
  if (id.size() != 3 && id.size() != 8) bad(where, "CAN ID must have 3 (11-bit) or 8 (29-bit) hex digits", line);
  std::uint32_t value = 0;
  for (char c : id) {
    const int h = hex_value(c);
    if (h < 0) bad(where, "CAN ID is not hex", line);
    value = value << 4U | static_cast<std::uint32_t>(h);
  }
  r.frame.extended = id.size() == 8;
  r.frame.id = value;
  pos = hash + 1;
  r.frame.fd = pos < line.size() && line[pos] == '#';
  r.frame.brs = false;
  if (r.frame.fd) {
    ++pos;
    if (pos >= line.size()) bad(where, "CAN FD frame needs a flags nibble after '##'", line);
    const int flags = hex_value(line[pos]);
    if (flags < 0) bad(where, "CAN FD flags nibble is not hex", line);
    r.frame.brs = (flags & kFlagBrs) != 0;
    ++pos;
  } else if (pos < line.size() && (line[pos] == 'R' || line[pos] == 'r')) {
    bad(where, "remote frames are not supported", line);
  }
  std::size_t end = line.size();
  while (end > pos && (line[end - 1] == '\r' || line[end - 1] == ' ')) --end;
  // python-can's canutils writer appends the direction, " R" (received) or " T" (sent);
  // candump -l does not. Accept exactly that, nothing else.
  const std::size_t data_end = line.find(' ', pos);
  if (data_end != std::string::npos && data_end < end) {
    const std::string rest = line.substr(data_end + 1, end - data_end - 1);
    if (rest != "R" && rest != "T") bad(where, "unexpected text after the data", line);
    end = data_end;
  }
  const std::string hex = line.substr(pos, end - pos);
  if (hex.size() % 2 != 0) bad(where, "data has an odd number of hex digits", line);
  if (hex.size() / 2 > r.frame.data.size()) bad(where, "more than 64 data bytes", line);
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    const int hi = hex_value(hex[i]), lo = hex_value(hex[i + 1]);
    if (hi < 0 || lo < 0) bad(where, "data is not hex", line);
    r.frame.data[i / 2] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  r.frame.len = static_cast<std::uint8_t>(hex.size() / 2);
  try {
    validate_frame(r.frame, where);
  } catch (const TransportError& e) {
    throw CandumpError(std::string(e.what()) + " in '" + line + "'");
  }
  return r;
}

void CandumpWriter::write(std::uint64_t simulated_us, const CanFrame& frame) {
  validate_frame(frame, "candump writer");
  line_.clear();  // keeps its capacity: no allocation per frame
  append_candump_line(line_, kRecordingEpochUs + simulated_us, interface_, frame);
  line_ += '\n';
  out_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
  if (!out_) throw TransportError("candump writer: write failed");
  ++lines_;
}

std::optional<LogRecord> CandumpReader::next() {
  // Bounded: a line is read up to kMaxCandumpLineBytes, never more, so a file without line
  // breaks cannot make the reader allocate without limit.
  for (;;) {
    std::string line;
    bool terminated = false;
    int c = 0;
    while ((c = in_.get()) != std::char_traits<char>::eof()) {
      if (c == '\n') {
        terminated = true;
        break;
      }
      if (line.size() >= kMaxCandumpLineBytes) {
        throw CandumpError(source_ + ":" + std::to_string(line_number_ + 1) + ": line longer than " +
                           std::to_string(kMaxCandumpLineBytes) + " bytes");
      }
      line += static_cast<char>(c);
    }
    if (!terminated && line.empty()) return std::nullopt;  // clean end of file
    ++line_number_;
    const std::string where = source_ + ":" + std::to_string(line_number_);
    // Every writer (candump -l, python-can, ours) ends each record with a newline; a last line
    // without one is a file cut mid-record, which can still look like a shorter valid frame.
    if (!terminated) throw CandumpError(where + ": last line has no newline (the file was cut?)");
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    ++records_;
    LogRecord r = parse_candump_line(line, where);
    if (r.timestamp_us >= kRecordingEpochUs) r.timestamp_us -= kRecordingEpochUs;
    return r;
  }
}

}  // namespace cfn::transport
