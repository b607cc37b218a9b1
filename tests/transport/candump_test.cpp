// candump logs: exact line format, round trip through writer and reader, errors naming the
// line, and that can-utils (log2asc, canplayer) and python-can's LogReader read what we write.
#include "transport/candump.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace cfn::transport {
namespace {

CanFrame fd_frame(std::uint32_t id, std::uint8_t len, std::uint8_t seed) {
  CanFrame f;
  f.id = id;
  f.len = len;
  for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(seed + 17U * i);
  return f;
}

CanFrame classic_standard() {
  CanFrame f;
  f.id = 0x123;
  f.extended = false;
  f.fd = false;
  f.brs = false;
  f.len = 4;
  f.data = {0xDE, 0xAD, 0xBE, 0xEF};
  return f;
}

std::vector<LogRecord> sample_records() {
  return {
      {2000, "can0", fd_frame(0x08606401U, 16, 1)},
      {2000, "can0", fd_frame(0x1460820AU, 64, 9)},
      {1'234'567'890ULL, "can0", fd_frame(0x0000000AU, 0, 0)},
      {4'000'001ULL, "can0", classic_standard()},
  };
}

// Runs a shell command, returns its stdout+stderr and sets `status` to its exit code.
std::string run(const std::string& command, int& status) {
  std::string output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) {
    status = -1;
    return output;
  }
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) output += buffer.data();
  const int raw = pclose(pipe);
  status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return output;
}

std::string write_sample_log(const std::string& name) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream out(path);
  CandumpWriter writer(out);
  for (const LogRecord& r : sample_records()) writer.write(r.timestamp_us, r.frame);
  return path;
}

std::string hex_spaced(const CanFrame& f) {
  std::string s;
  char b[4];
  for (std::size_t i = 0; i < f.len; ++i) {
    std::snprintf(b, sizeof b, i ? " %02X" : "%02X", f.data[i]);
    s += b;
  }
  return s;
}

TEST(CandumpFormat, WritesCanUtilsCompactLines) {
  // FD: 8-digit ID, '##', flags nibble 1 (BRS), data upper-case; timestamp zero-padded
  // seconds and 6 microsecond digits, as `candump -l` writes them.
  CanFrame f = fd_frame(0x08606401U, 2, 0xAB);
  EXPECT_EQ(format_candump_line({2000, "can0", f}), "(0000000000.002000) can0 08606401##1ABBC");
  EXPECT_EQ(format_candump_line({4'000'001, "vcan0", classic_standard()}),
            "(0000000004.000001) vcan0 123#DEADBEEF");
}

// The writer formats by hand; printf's conversions are the reference for every field,
// including a timestamp past 10 digits of seconds and IDs with leading zeros.
TEST(CandumpFormat, HandFormattedLinesMatchPrintfsConversions) {
  std::uint64_t x = 0x9E3779B97F4A7C15ULL;
  const auto next = [&x] {
    x ^= x << 13U;
    x ^= x >> 7U;
    x ^= x << 17U;
    return x;
  };
  const std::uint8_t fd_lengths[] = {0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (int k = 0; k < 2000; ++k) {
    CanFrame f;
    f.extended = (k % 3) != 0;
    f.fd = (k % 5) != 0;
    f.brs = f.fd && (k % 2) == 0;
    f.id = static_cast<std::uint32_t>(next() & (f.extended ? 0x1FFFFFFFU : 0x7FFU)) >> (k % 29);
    f.len = f.fd ? fd_lengths[k % 11] : static_cast<std::uint8_t>(k % 9);
    for (std::uint8_t i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(next());
    const std::uint64_t t = k < 1000 ? next() % 100'000'000'000ULL : next() >> (k % 64);
    char head[64];
    std::snprintf(head, sizeof head, "(%010llu.%06llu) vcan1 ", static_cast<unsigned long long>(t / 1'000'000U),
                  static_cast<unsigned long long>(t % 1'000'000U));
    char id[16];
    std::snprintf(id, sizeof id, f.extended ? "%08X" : "%03X", static_cast<unsigned>(f.id));
    std::string expected = std::string(head) + id + (f.fd ? (f.brs ? "##1" : "##0") : "#");
    for (std::uint8_t i = 0; i < f.len; ++i) {
      char b[3];
      std::snprintf(b, sizeof b, "%02X", f.data[i]);
      expected += b;
    }
    ASSERT_EQ(format_candump_line({t, "vcan1", f}), expected) << "record " << k;
    std::stringstream out;
    CandumpWriter writer(out, "vcan1");
    writer.write(0, f);
    writer.write(t - kRecordingEpochUs, f);  // unsigned wrap: the line's time is t
    ASSERT_EQ(out.str().substr(out.str().find('\n') + 1), expected + "\n") << "record " << k;
  }
}

TEST(CandumpFormat, WriterAndReaderRoundTrip) {
  std::stringstream log;
  CandumpWriter writer(log);
  for (const LogRecord& r : sample_records()) writer.write(r.timestamp_us, r.frame);
  EXPECT_EQ(writer.lines(), 4U);
  CandumpReader reader(log, "memory.log");
  for (const LogRecord& expected : sample_records()) {
    const auto got = reader.next();
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->timestamp_us, expected.timestamp_us);
    EXPECT_EQ(got->interface_name, "can0");
    EXPECT_EQ(got->frame, expected.frame);
  }
  EXPECT_FALSE(reader.next().has_value());
}

TEST(CandumpFormat, BadLinesNameTheFileLineAndProblem) {
  const std::pair<const char*, const char*> cases[] = {
      {"0.000001 can0 123#00", "expected '('"},
      {"(0.01) can0 123#00", "6 microsecond digits"},
      {"(0.000001) can0 12#00", "3 (11-bit) or 8 (29-bit)"},
      {"(0.000001) can0 123#0", "odd number"},
      {"(0.000001) can0 123#GG", "not hex"},
      {"(0.000001) can0 12345678##1" "000102030405060708", "not a valid CAN FD length"},
      {"(0.000001) can0 123#R", "remote frames"},
      {"(0.000001) can0 123", "missing '#'"},
      {"(0.000001) can0 123#00 X", "unexpected text after the data"},
  };
  for (const auto& [line, reason] : cases) {
    std::stringstream log;
    log << "(0000000000.000001) can0 123#00\n\n" << line << "\n";
    CandumpReader reader(log, "bad.log");
    ASSERT_TRUE(reader.next().has_value());
    try {
      reader.next();
      ADD_FAILURE() << "no error for " << line;
    } catch (const CandumpError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("bad.log:3"), std::string::npos) << what;
      EXPECT_NE(what.find(reason), std::string::npos) << what;
    }
  }
}

TEST(CandumpFormat, ALogCutMidLineIsAnErrorNamingTheLine) {
  // Cut after an even number of hex digits: the rest of the line still parses as a shorter
  // frame (8 of 12 bytes is a valid classic length), so only the missing newline tells.
  std::stringstream log;
  log << "(0000000000.000001) can0 123#00\n" << "(0000000000.000002) can0 123#0011223344556677";
  CandumpReader reader(log, "cut.log");
  ASSERT_TRUE(reader.next().has_value());
  try {
    reader.next();
    ADD_FAILURE() << "a cut last line was accepted";
  } catch (const CandumpError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cut.log:2"), std::string::npos) << what;
    EXPECT_NE(what.find("no newline"), std::string::npos) << what;
  }
}

TEST(CandumpFormat, OverlongLinesAreRefusedWithoutReadingThemWhole) {
  std::stringstream log;
  log << "(0000000000.000001) can0 123#" << std::string(100000, '0') << "\n";
  CandumpReader reader(log, "long.log");
  try {
    reader.next();
    ADD_FAILURE() << "an overlong line was accepted";
  } catch (const CandumpError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("long.log:1"), std::string::npos) << what;
    EXPECT_NE(what.find("longer than"), std::string::npos) << what;
  }
  EXPECT_LT(log.tellg(), std::streampos(1024));  // stopped at the bound, did not slurp the line
}

TEST(CandumpFormat, ReadsPythonCanLinesWithTheirDirectionSuffix) {
  // python-can's canutils writer (can.Logger to a .log file) appends " R" or " T".
  std::stringstream log;
  log << "(1700000000.000001) can0 0C00640A##1" "0102030405060708090A0B8C R\n"
      << "(1700000000.000002) can0 123#DEAD T\n";
  CandumpReader reader(log, "python-can.log");
  const auto fd = reader.next();
  ASSERT_TRUE(fd.has_value());
  EXPECT_TRUE(fd->frame.fd);
  EXPECT_EQ(fd->frame.id, 0x0C00640AU);
  EXPECT_EQ(fd->frame.len, 12);
  EXPECT_EQ(fd->frame.data[11], 0x8C);
  const auto classic = reader.next();
  ASSERT_TRUE(classic.has_value());
  EXPECT_EQ(classic->frame.len, 2);
  EXPECT_EQ(classic->frame.data[0], 0xDE);
  EXPECT_FALSE(reader.next().has_value());
}

TEST(CandumpInterop, PythonCanLogReaderReadsOurLog) {
  const std::string path = write_sample_log("python_can.log");
  int status = 0;
  const std::string out = run(
      "/usr/bin/python3 -c \"import can, sys\n"
      "for m in can.LogReader(sys.argv[1]):\n"
      "    print('%.6f %X %d %d %d %d %s' % (m.timestamp, m.arbitration_id, m.is_extended_id, m.is_fd,"
      " m.bitrate_switch, m.dlc, m.data.hex().upper()))\" " + path, status);
  ASSERT_EQ(status, 0) << out;
  std::istringstream lines(out);
  for (const LogRecord& r : sample_records()) {
    std::string line;
    ASSERT_TRUE(static_cast<bool>(std::getline(lines, line))) << out;
    char expected[256];
    std::string hex;
    for (std::size_t i = 0; i < r.frame.len; ++i) {
      char b[3];
      std::snprintf(b, sizeof b, "%02X", r.frame.data[i]);
      hex += b;
    }
    std::snprintf(expected, sizeof expected, "%llu.%06llu %X %d %d %d %d %s",
                  static_cast<unsigned long long>((kRecordingEpochUs + r.timestamp_us) / 1'000'000),
                  static_cast<unsigned long long>((kRecordingEpochUs + r.timestamp_us) % 1'000'000), r.frame.id,
                  r.frame.extended ? 1 : 0, r.frame.fd ? 1 : 0, r.frame.brs ? 1 : 0, r.frame.len, hex.c_str());
    EXPECT_EQ(line, std::string(expected));
  }
}

TEST(CandumpFormat, RecordingsAreStampedFromTheEpochAndReadBackAsSimulatedTime) {
  std::stringstream log;
  CandumpWriter writer(log);
  writer.write(14'000, fd_frame(0x08606401U, 2, 0xAB));
  EXPECT_EQ(log.str(), "(1700000000.014000) can0 08606401##1ABBC\n");
  CandumpReader reader(log, "epoch.log");
  const auto r = reader.next();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->timestamp_us, 14'000U);
}

TEST(CandumpInterop, Log2ascWritesOneHeaderForARecording) {
  // log2asc takes a first timestamp of 0 s for "none" and repeats its header for every frame of
  // that second; recordings start from the epoch-like base instead.
  const std::string path = write_sample_log("log2asc-header.log");
  int status = 0;
  const std::string out = run("log2asc -I " + path + " can0", status);
  ASSERT_EQ(status, 0) << out;
  std::size_t headers = 0;
  for (std::size_t pos = out.find("base hex"); pos != std::string::npos; pos = out.find("base hex", pos + 1)) ++headers;
  EXPECT_EQ(headers, 1U) << out;
}

TEST(CandumpInterop, Log2ascConvertsEveryFrame) {
  const std::string path = write_sample_log("log2asc.log");
  int status = 0;
  const std::string out = run("log2asc -I " + path + " can0", status);
  ASSERT_EQ(status, 0) << out;
  for (const LogRecord& r : sample_records()) {
    char id[16];
    // ASC writes extended IDs in hex with a trailing 'x', standard ones plain.
    std::snprintf(id, sizeof id, r.frame.extended ? "%Xx" : "%X", r.frame.id);
    const std::string bytes = hex_spaced(r.frame);
    bool found = false;
    std::istringstream lines(out);
    std::string line;
    while (std::getline(lines, line)) {
      found = found || (line.find(std::string(" ") + id + " ") != std::string::npos &&
                        line.find(bytes) != std::string::npos &&
                        (line.find("CANFD") != std::string::npos) == r.frame.fd);
    }
    EXPECT_TRUE(found) << "frame " << id << " [" << bytes << "] not in:\n" << out;
  }
}

TEST(CandumpInterop, CanplayerReplaysOurLogToStdout) {
  const std::string path = write_sample_log("canplayer.log");
  int status = 0;
  const std::string out = run("canplayer -t -I " + path + " stdout=can0", status);
  if (status != 0 && out.find("Address family not supported") != std::string::npos) {
    GTEST_SKIP() << "canplayer opens a CAN_RAW socket even for stdout and this kernel has no "
                    "SocketCAN: " << out;
  }
  ASSERT_EQ(status, 0) << out;
  std::istringstream lines(out);
  std::string line;
  std::size_t n = 0;
  const auto expected = sample_records();
  while (std::getline(lines, line) && n < expected.size()) {
    const LogRecord r = parse_candump_line(line, "canplayer stdout");
    EXPECT_EQ(r.frame, expected[n].frame) << line;
    ++n;
  }
  EXPECT_EQ(n, expected.size()) << out;
}

}  // namespace
}  // namespace cfn::transport
