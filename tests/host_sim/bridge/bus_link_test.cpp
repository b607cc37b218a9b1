// BusLink: the host end of the lockstep over a bus, against the firmware loop (run_sil) in a
// thread on the mem bus. The same race in-process and over the bus gives the same flight log;
// the recording replays with zero differences; a silent firmware ends the race with a clear
// error and a flushed, incomplete flight log.
#include "firmware/platform/posix/replay.hpp"
#include "firmware/platform/posix/sil_loop.hpp"
#include "host_sim/bridge/bus_link.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/race.hpp"
#include "transport/candump.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace cfn::bridge {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

eval::RaceOptions short_race(const fs::path& out, const std::string& name, bool camera = false) {
  eval::RaceOptions o;
  o.camera = camera;  // 60 Hz CameraFrame: 49-frame transfers in the lockstep
  o.track_file = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/test/test-01-oval.json";
  o.out_dir = out;
  o.run_name = name;
  o.time_limit_s = 1.5;  // short: ends with the documented time-limit error, log marked incomplete
  o.show_progress = false;
  return o;
}

// run_race ends a race cut by the time limit with an exception; the flight log is still written.
std::string fly(const eval::RaceOptions& o, FcLink& link) {
  try {
    eval::run_race(o, link);
  } catch (const FcTimeout&) {
    throw;
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("cfn-bus-link-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The firmware loop on a mem bus in a thread, stopped and joined on destruction.
class FirmwareThread {
 public:
  explicit FirmwareThread(const std::string& spec) : bus_(transport::open_bus(spec)) {
    thread_ = std::thread([this] { result_ = sil::run_sil(*bus_, sil::SilOptions{}, &stop_); });
  }
  ~FirmwareThread() {
    stop_ = true;
    thread_.join();
  }

 private:
  std::unique_ptr<transport::Bus> bus_;
  std::atomic<bool> stop_{false};
  sil::SilResult result_;
  std::thread thread_;
};

TEST(BusLink, RaceOverMemBusGivesTheInProcessFlightLogAndReplaysIdentically) {
  const fs::path dir = fresh_dir("mem");
  InProcessLink in_process;
  const std::string why_in = fly(short_race(dir, "inproc", true), in_process);

  FirmwareThread firmware("mem:bus-link-race");
  BusLink bus_link(transport::open_bus("mem:bus-link-race"));
  const std::string why_bus = fly(short_race(dir, "bus", true), bus_link);
  EXPECT_EQ(why_in, "race inproc: time limit of 1.500000 s reached before the race ended");
  EXPECT_EQ(why_bus, "race bus: time limit of 1.500000 s reached before the race ended");

  const std::string log_in = slurp(dir / "inproc.csv"), log_bus = slurp(dir / "bus.csv");
  ASSERT_GT(log_in.size(), 10000U);
  EXPECT_TRUE(log_in == log_bus) << "flight logs differ";

  // The recording beside the flight log replays into a fresh node with zero differences.
  const fs::path rec = dir / "bus.candump.log";
  ASSERT_EQ(bus_link.recording(), rec);
  std::ifstream in(rec);
  const sil::ReplayReport r = sil::replay(in, rec.string());
  EXPECT_TRUE(r.identical()) << sil::describe(r, rec.string());
  EXPECT_EQ(r.steps, 750U);  // 1.5 s at 500 Hz
  EXPECT_EQ(r.expected_frames, r.replayed_frames);
  EXPECT_EQ(r.host_frames + r.expected_frames, bus_link.frames_sent() + bus_link.frames_received());
  // 90 camera frames of 49 CAN frames each went over the bus.
  EXPECT_GE(r.host_frames, 90U * 49U + 750U * 3U);
}

TEST(BusLink, ReplayNamesTheFirstDivergingFrameOfAnEditedRecording) {
  const fs::path dir = fresh_dir("edit");
  {
    FirmwareThread firmware("mem:bus-link-edit");
    BusLink link(transport::open_bus("mem:bus-link-edit"));
    fly(short_race(dir, "run"), link);
  }
  // Edit one byte of the 200th MotorCommand frame (subject 200 = 0xC8, node 10: 08 60 C8 0A).
  std::ifstream in(dir / "run.candump.log");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::size_t seen = 0, edited = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].find(" 0860C80A##") != std::string::npos && ++seen == 200) {
      const std::size_t pos = lines[i].find("##") + 3 + 2 * 5;  // motor 0, lowest byte
      lines[i][pos] = lines[i][pos] == '0' ? '1' : '0';
      edited = i + 1;
      break;
    }
  }
  ASSERT_GT(edited, 0U);
  std::stringstream changed;
  for (const auto& l : lines) changed << l << '\n';
  const sil::ReplayReport r = sil::replay(changed, "run.candump.log");
  ASSERT_FALSE(r.identical());
  EXPECT_EQ(r.differences, 1U);
  EXPECT_EQ(r.first->line, edited);
  EXPECT_NE(r.first->expected, r.first->got);
  const std::string text = sil::describe(r, "run.candump.log");
  EXPECT_NE(text.find("run.candump.log:" + std::to_string(edited)), std::string::npos) << text;
}

TEST(BusLink, EmptyAndCutRecordingsAreErrorsNotIdenticalReplays) {
  std::stringstream empty;
  try {
    sil::replay(empty, "empty.candump.log");
    ADD_FAILURE() << "an empty recording replayed";
  } catch (const transport::CandumpError& e) {
    EXPECT_NE(std::string(e.what()).find("empty.candump.log: no records"), std::string::npos) << e.what();
  }
  const fs::path dir = fresh_dir("cut");
  {
    FirmwareThread firmware("mem:bus-link-cut");
    BusLink link(transport::open_bus("mem:bus-link-cut"));
    fly(short_race(dir, "run"), link);
  }
  std::ifstream in(dir / "run.candump.log");
  std::stringstream whole;
  whole << in.rdbuf();
  // Cut in the middle of the last line after an even count of hex digits.
  std::string text = whole.str();
  text.pop_back();  // the newline
  text.resize(text.size() - 4);
  const std::size_t lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  std::stringstream cut(text);
  try {
    sil::replay(cut, "cut.candump.log");
    ADD_FAILURE() << "a cut recording replayed";
  } catch (const transport::CandumpError& e) {
    EXPECT_NE(std::string(e.what()).find("cut.candump.log:" + std::to_string(lines)), std::string::npos)
        << e.what();
  }
}

TEST(BusLink, SilentFirmwareEndsTheRaceWithAClearErrorAndAFlushedLog) {
  const fs::path dir = fresh_dir("silent");
  BusLinkOptions o;
  o.answer_timeout = std::chrono::milliseconds(200);
  o.wait_for_announce = false;  // nobody will announce: the first step must time out
  BusLink link(transport::open_bus("mem:bus-link-silent"), o);
  const auto start = std::chrono::steady_clock::now();
  try {
    eval::run_race(short_race(dir, "silent"), link);
    FAIL() << "the race did not fail";
  } catch (const FcTimeout& e) {
    EXPECT_EQ(std::string(e.what()).rfind("fc_sil did not answer step 0 within 200 ms (", 0), 0U) << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  const std::string log = slurp(dir / "silent.csv");
  EXPECT_NE(log.find("# incomplete: fc_sil did not answer step 0 within 200 ms"), std::string::npos) << log;
}

TEST(BusLink, FirmwareThatStopsMidRaceEndsItWithTheStepNamedAndRowsKept) {
  const fs::path dir = fresh_dir("stops");
  BusLinkOptions o;
  o.answer_timeout = std::chrono::milliseconds(1000);  // generous: the machine may be loaded
  auto firmware = std::make_unique<FirmwareThread>("mem:bus-link-stops");
  BusLink link(transport::open_bus("mem:bus-link-stops"), o);
  // Fly 100 steps, then stop the firmware thread: step 100 gets no answer.
  struct Killer : FcLink {
    FcLink* inner;
    std::unique_ptr<FirmwareThread>* fw;
    void begin_run(const fs::path& log) override { inner->begin_run(log); }
    FcResponse step(const FcRequest& r) override {
      if (r.step == 100) fw->reset();
      return inner->step(r);
    }
  } killer;
  killer.inner = &link;
  killer.fw = &firmware;
  try {
    eval::run_race(short_race(dir, "stops"), killer);
    FAIL() << "the race did not fail";
  } catch (const FcTimeout& e) {
    EXPECT_EQ(std::string(e.what()).rfind("fc_sil did not answer step 100 within 1000 ms (", 0), 0U) << e.what();
  }
  const std::string log = slurp(dir / "stops.csv");
  EXPECT_NE(log.find("# incomplete: fc_sil did not answer step 100"), std::string::npos);
  std::size_t rows = 0;
  for (char c : log) rows += c == '\n';
  EXPECT_GE(rows, 100U);  // header + 100 steps + the incomplete mark
  // The recording keeps every whole step flown: the replay of the 100 answered steps matches.
  std::ifstream rec(dir / "stops.candump.log");
  const sil::ReplayReport r = sil::replay(rec, "stops.candump.log");
  EXPECT_EQ(r.steps, 101U);  // the 101st tick was sent, never answered
  // ... and its answer is what the recording lacks: 2 telemetry frames (step 100 is a
  // telemetry step) and the MotorCommand, once for the step and once for each re-send of it
  // (the replayed node answers a repeated step again).
  ASSERT_GT(link.lockstep().retries, 0U);
  EXPECT_EQ(r.differences, 3U * (1U + link.lockstep().retries)) << sil::describe(r, "stops.candump.log");
}

}  // namespace
}  // namespace cfn::bridge
