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
#include "transport/mem_bus.hpp"
#include "tests/support/scratch.hpp"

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
using cfn::test_support::fresh_scratch_dir;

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

// The firmware loop on a mem bus in a thread, stopped and joined on destruction.
class FirmwareThread {
 public:
  explicit FirmwareThread(const std::string& spec, sil::SilOptions options = {})
      : bus_(transport::open_bus(spec)), options_(options) {
    thread_ = std::thread([this] { result_ = sil::run_sil(*bus_, options_, &stop_); });
  }
  transport::FaultCounts fault_counts() const {
    return dynamic_cast<const transport::MemBus&>(*bus_).fault_counts();
  }
  ~FirmwareThread() {
    stop_ = true;
    thread_.join();
  }

 private:
  std::unique_ptr<transport::Bus> bus_;
  sil::SilOptions options_;
  std::atomic<bool> stop_{false};
  sil::SilResult result_;
  std::thread thread_;
};

TEST(BusLink, RaceOverMemBusGivesTheInProcessFlightLogAndReplaysIdentically) {
  const fs::path dir = fresh_scratch_dir("mem");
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
  // While the link lives, the file holds every whole step but the latest (flushed during the
  // next step's wait, off the lockstep's path); ending the run writes the rest.
  {
    std::ifstream live(rec);
    const sil::ReplayReport r = sil::replay(live, rec.string());
    EXPECT_TRUE(r.identical()) << sil::describe(r, rec.string());
    EXPECT_EQ(r.steps, 749U);
  }
  bus_link.end_run();
  std::ifstream in(rec);
  const sil::ReplayReport r = sil::replay(in, rec.string());
  EXPECT_TRUE(r.identical()) << sil::describe(r, rec.string());
  EXPECT_EQ(r.steps, 750U);  // 1.5 s at 500 Hz
  EXPECT_EQ(r.expected_frames, r.replayed_frames);
  EXPECT_EQ(r.host_frames + r.expected_frames, bus_link.frames_sent() + bus_link.frames_received());
  // 90 camera frames of 49 CAN frames each went over the bus.
  EXPECT_GE(r.host_frames, 90U * 49U + 750U * 3U);
}

TEST(BusLink, InjectedFaultsFlyTheSameInProcessAndOverTheBus) {
  const fs::path dir = fresh_scratch_dir("faults");
  eval::RaceOptions in_o = short_race(dir, "inproc", true), bus_o = short_race(dir, "bus", true);
  in_o.faults = bus_o.faults = parse_faults("imu-loss@0.6,camera-loss@0.4,waypoints-loss@0.5");
  InProcessLink in_process;
  fly(in_o, in_process);
  FirmwareThread firmware("mem:bus-link-faults");
  BusLink bus_link(transport::open_bus("mem:bus-link-faults"));
  fly(bus_o, bus_link);
  const std::string log_in = slurp(dir / "inproc.csv"), log_bus = slurp(dir / "bus.csv");
  ASSERT_GT(log_in.size(), 10000U);
  EXPECT_TRUE(log_in == log_bus) << "flight logs differ";
  EXPECT_NE(log_in.find(",1,4,"), std::string::npos);  // Armed, waypoints stale (hover)
  EXPECT_NE(log_in.find(",2,9,"), std::string::npos);  // Failsafe, flags IMU stale + failsafe
}

// The fault matrix: 1 % of the frames one side sends are dropped, duplicated, reordered or
// delayed (mem bus, seeded). The lockstep re-sends what is missing and the firmware flies every
// step once, so the flight log is byte-identical to the fault-free in-process flight.
struct FaultCase {
  const char* fault;
  bool host_sends;  // faults on what the host sends (else on what the firmware sends)
};

class BusLinkFaults : public ::testing::TestWithParam<FaultCase> {};

TEST_P(BusLinkFaults, OnePercentFaultsLeaveTheFlightLogByteIdentical) {
  const FaultCase c = GetParam();
  const std::string tag = std::string(c.fault) + (c.host_sends ? "-host" : "-firmware");
  const fs::path ref_dir = fresh_scratch_dir("faults-ref-" + tag), dir = fresh_scratch_dir("faults-" + tag);
  InProcessLink in_process;
  fly(short_race(ref_dir, "race", true), in_process);

  const std::string hub = "mem:faults-" + tag;
  const std::string faulty = hub + "?seed=7&" + c.fault + "=0.01";
  std::ostringstream firmware_end;
  sil::SilOptions so;
  so.record = &firmware_end;
  BusLinkOptions o;
  o.retry_after = std::chrono::milliseconds(2);
  {
    FirmwareThread firmware(c.host_sends ? hub : faulty, so);
    BusLink link(transport::open_bus(c.host_sends ? faulty : hub), o);
    fly(short_race(dir, "race", true), link);
    const transport::FaultCounts n =
        c.host_sends ? dynamic_cast<transport::MemBus&>(link.bus()).fault_counts() : firmware.fault_counts();
    EXPECT_GT(n.dropped + n.duplicated + n.reordered + n.delayed, 0U) << "the faults must have happened";
  }
  EXPECT_TRUE(slurp(ref_dir / "race.csv") == slurp(dir / "race.csv")) << "flight logs differ under " << tag;
  // The firmware end's recording is what crossed the bus there: it replays exactly, faults and all.
  std::istringstream rec(firmware_end.str());
  const sil::ReplayReport r = sil::replay(rec, "firmware-end.candump.log");
  EXPECT_TRUE(r.identical()) << sil::describe(r, "firmware-end.candump.log");
  EXPECT_EQ(r.steps, 750U);
}

INSTANTIATE_TEST_SUITE_P(Matrix, BusLinkFaults,
                         ::testing::Values(FaultCase{"drop", true}, FaultCase{"drop", false},
                                           FaultCase{"duplicate", true}, FaultCase{"duplicate", false},
                                           FaultCase{"reorder", true}, FaultCase{"reorder", false},
                                           FaultCase{"delay", true}, FaultCase{"delay", false}),
                         [](const ::testing::TestParamInfo<FaultCase>& i) {
                           return std::string(i.param.fault) + (i.param.host_sends ? "FromHost" : "FromFirmware");
                         });

TEST(BusLink, BitFlipsAreCountedAndNeverCrashTheRace) {
  // Cyphal/CAN protects multi-frame transfers by their CRC; single frames rely on the CAN
  // controller's CRC, which a virtual bus does not have. So a flip is either caught (counted)
  // or changes a value: the race stays identical or ends with a clear error, never a crash.
  const fs::path ref_dir = fresh_scratch_dir("flip-ref"), dir = fresh_scratch_dir("flip");
  InProcessLink in_process;
  fly(short_race(ref_dir, "race", true), in_process);
  BusLinkOptions o;
  o.retry_after = std::chrono::milliseconds(2);
  FirmwareThread firmware("mem:flips?seed=3&flip=0.01");
  BusLink link(transport::open_bus("mem:flips?seed=4&flip=0.01"), o);
  std::string outcome;
  try {
    outcome = fly(short_race(dir, "race", true), link);
  } catch (const std::exception& e) {
    outcome = e.what();
  }
  const bool identical = slurp(ref_dir / "race.csv") == slurp(dir / "race.csv");
  EXPECT_TRUE(identical || !outcome.empty()) << outcome;
  std::printf("bit flips: %s; flight log %s\n", outcome.c_str(), identical ? "identical" : "differs");
  // A race that flew to its time limit met many flips: some were caught and counted. (One that
  // ended early did so with a clear error, e.g. a flipped motor command the physics refuses.)
  if (outcome.find("time limit") == std::string::npos) return;
  EXPECT_GT(link.rx().crc_error + link.rx().malformed + link.rx().wrong_toggle + link.rx().missing_start +
                (link.last_status() ? link.last_status()->rx_errors : 0U),
            0U)
      << "1 % flips over 1.5 s of camera traffic must hit some multi-frame transfer";
}

TEST(BusLink, AHostThatStallsTwoSecondsFliesTheSameFlight) {
  // From the firmware's side a SIGSTOPped host and a host stuck in one step look the same: no
  // frame for 2 s. The firmware must not reboot, disarm or step: the flight is unchanged.
  const fs::path ref_dir = fresh_scratch_dir("stall-ref"), dir = fresh_scratch_dir("stall");
  InProcessLink in_process;
  fly(short_race(ref_dir, "race"), in_process);
  FirmwareThread firmware("mem:stall");
  BusLink link(transport::open_bus("mem:stall"));
  struct Staller : FcLink {
    FcLink* inner = nullptr;
    void begin_run(const fs::path& log) override { inner->begin_run(log); }
    FcResponse step(const FcRequest& r) override {
      if (r.step == 300) std::this_thread::sleep_for(std::chrono::seconds(2));
      return inner->step(r);
    }
  } staller;
  staller.inner = &link;
  fly(short_race(dir, "race"), staller);
  EXPECT_TRUE(slurp(ref_dir / "race.csv") == slurp(dir / "race.csv")) << "a host stall changed the flight";
}

TEST(BusLink, ReplayNamesTheFirstDivergingFrameOfAnEditedRecording) {
  const fs::path dir = fresh_scratch_dir("edit");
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
  const fs::path dir = fresh_scratch_dir("cut");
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
  const fs::path dir = fresh_scratch_dir("silent");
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
  const fs::path dir = fresh_scratch_dir("stops");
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
  // (Re-sends of earlier steps, on a loaded machine, were answered and replay identically.)
  ASSERT_GT(link.lockstep().retries, 0U);
  EXPECT_EQ(r.differences % 3U, 0U) << sil::describe(r, "stops.candump.log");
  EXPECT_GE(r.differences, 6U) << "step 100 and at least one re-send of it";
  EXPECT_LE(r.differences, 3U * (1U + link.lockstep().retries)) << sil::describe(r, "stops.candump.log");
}

}  // namespace
}  // namespace cfn::bridge
