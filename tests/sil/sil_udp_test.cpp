// A real fc_sil process over the udp bus (run only inside tests/transport/netns_run.sh, a
// private network namespace with nothing but loopback): the same race as in-process gives the
// same flight log; its recording replays identically; a killed fc_sil ends the race with a clear
// error; python-can records the SIL bus and reads the project's candump logs.
#include "firmware/platform/posix/replay.hpp"
#include "host_sim/bridge/bus_link.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/race.hpp"
#include "transport/can_tools.hpp"

#include "tests/host_sim/world/test_tracks.hpp"

#include <gtest/gtest.h>

#include <signal.h>
#include <cstdlib>
#include <unistd.h>
#include <sys/wait.h>

#include "transport/udp_multicast.hpp"
#include "tests/support/scratch.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace cfn::bridge {
namespace {

namespace fs = std::filesystem;
using cfn::test_support::fresh_scratch_dir;
const std::string kSpec = "udp://239.74.163.2:43113";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

eval::RaceOptions short_race(const fs::path& out, const std::string& name) {
  eval::RaceOptions o;
  o.track_file = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/test/test-01-oval.json";
  o.out_dir = out;
  o.run_name = name;
  o.time_limit_s = 1.5;
  o.show_progress = false;
  return o;
}

void fly_to_time_limit(const eval::RaceOptions& o, FcLink& link) {
  try {
    eval::run_race(o, link);
    FAIL() << "expected the time limit to end the race";
  } catch (const FcTimeout&) {
    throw;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("time limit"), std::string::npos) << e.what();
  }
}

#define refuse_outside_private_namespace() \
  ASSERT_TRUE(cfn::transport::only_loopback_interfaces()) << "not in a private network namespace; run via netns_run.sh"

TEST(SilUdp, FcSilProcessFliesTheInProcessFlightLogAndTheRecordingReplays) {
  refuse_outside_private_namespace();
  const fs::path dir = fresh_scratch_dir("race");
  InProcessLink in_process;
  fly_to_time_limit(short_race(dir, "inproc"), in_process);
  {
    auto bus = transport::open_bus(kSpec);
    FcSilProcess fc_sil(CFN_FC_SIL, kSpec);
    BusLink link(std::move(bus));
    fly_to_time_limit(short_race(dir, "sil"), link);
  }
  EXPECT_TRUE(slurp(dir / "inproc.csv") == slurp(dir / "sil.csv")) << "flight logs differ";
  std::ifstream rec(dir / "sil.candump.log");
  const sil::ReplayReport r = sil::replay(rec, "sil.candump.log");
  EXPECT_TRUE(r.identical()) << sil::describe(r, "sil.candump.log");
  EXPECT_EQ(r.steps, 750U);
}

TEST(SilUdp, KilledFcSilEndsTheRaceWithAClearErrorWithinASecond) {
  refuse_outside_private_namespace();
  const fs::path dir = fresh_scratch_dir("killed");
  auto bus = transport::open_bus(kSpec);
  FcSilProcess fc_sil(CFN_FC_SIL, kSpec);
  BusLinkOptions o;
  o.peer_exited = [&fc_sil] { return fc_sil.exited(); };
  BusLink link(std::move(bus), o);  // the default liveness bound is a minute: not what ends this
  struct Killer : FcLink {
    FcLink* inner = nullptr;
    FcSilProcess* process = nullptr;
    std::chrono::steady_clock::time_point killed_at{};
    void begin_run(const fs::path& log) override { inner->begin_run(log); }
    FcResponse step(const FcRequest& r) override {
      if (r.step == 100) {
        ::kill(process->pid(), SIGKILL);
        killed_at = std::chrono::steady_clock::now();
      }
      return inner->step(r);
    }
  } killer;
  killer.inner = &link;
  killer.process = &fc_sil;
  try {
    eval::run_race(short_race(dir, "killed"), killer);
    FAIL() << "the race did not fail";
  } catch (const FcExited& e) {
    EXPECT_STREQ(e.what(), "fc_sil was killed by signal 9 while the host waited for step 100");
  }
  EXPECT_LT(std::chrono::steady_clock::now() - killer.killed_at, std::chrono::seconds(1));
  EXPECT_NE(slurp(dir / "killed.csv").find("# incomplete: fc_sil was killed by signal 9"),
            std::string::npos);
  EXPECT_FALSE(slurp(dir / "killed.candump.log").empty());
}

// The same 1.5 s race flown over udp with faults, both ways: in-process is the reference.
std::string reference_log(const std::string& name, bool camera) {
  const fs::path dir = fresh_scratch_dir("ref-" + name);
  InProcessLink in_process;
  eval::RaceOptions o = short_race(dir, "race");
  o.camera = camera;
  fly_to_time_limit(o, in_process);
  return slurp(dir / "race.csv");
}

TEST(SilUdp, OnePercentFaultsBothWaysLeaveTheFlightLogByteIdentical) {
  refuse_outside_private_namespace();
  // Drop, duplicate, reorder and delay at 1 % each, on what the host sends and on what fc_sil
  // sends (its own seed), with the camera on (49-frame transfers).
  const std::string faults = "drop=0.01&duplicate=0.01&reorder=0.01&delay=0.01";
  const std::string expected = reference_log("faults", true);
  const fs::path dir = fresh_scratch_dir("faults");
  BusLinkOptions o;
  o.retry_after = std::chrono::milliseconds(2);
  o.retry_max = std::chrono::milliseconds(8);
  std::uint64_t retries = 0;
  {
    auto bus = transport::open_bus(kSpec + "?seed=11&" + faults);
    FcSilProcess fc_sil(CFN_FC_SIL, kSpec + "?seed=12&" + faults);
    o.peer_exited = [&fc_sil] { return fc_sil.exited(); };
    BusLink link(std::move(bus), o);
    eval::RaceOptions r = short_race(dir, "race");
    r.camera = true;
    fly_to_time_limit(r, link);
    retries = link.lockstep().retries;
  }
  EXPECT_GT(retries, 0U);
  EXPECT_TRUE(expected == slurp(dir / "race.csv")) << "flight logs differ under udp faults";
}

// The cannelloni wire format (several frames per datagram: a camera step's 49-frame transfer
// in three datagrams of at most 1472 bytes) flies the in-process flight, and the host's recording of it replays.
TEST(SilUdp, CannelloniDatagramsFlyTheInProcessFlightWithTheCamera) {
  refuse_outside_private_namespace();
  const std::string expected = reference_log("cannelloni", true);
  const fs::path dir = fresh_scratch_dir("cannelloni");
  const std::string spec = kSpec + "?format=cannelloni";
  {
    auto bus = transport::open_bus(spec);
    EXPECT_EQ(bus->spec(), spec);
    FcSilProcess fc_sil(CFN_FC_SIL, spec);
    BusLinkOptions o;
    o.peer_exited = [&fc_sil] { return fc_sil.exited(); };
    BusLink link(std::move(bus), o);
    eval::RaceOptions r = short_race(dir, "race");
    r.camera = true;
    fly_to_time_limit(r, link);  // (a re-send on a slow step is allowed: it is timing, not loss)
  }
  EXPECT_TRUE(expected == slurp(dir / "race.csv")) << "flight logs differ over cannelloni datagrams";
  std::ifstream rec(dir / "race.candump.log");
  const sil::ReplayReport r = sil::replay(rec, "race.candump.log");
  EXPECT_TRUE(r.identical()) << sil::describe(r, "race.candump.log");
  EXPECT_EQ(r.steps, 750U);
}

TEST(SilUdp, FcSilStoppedForTwoSecondsFliesTheSameFlight) {
  refuse_outside_private_namespace();
  const std::string expected = reference_log("sigstop", false);
  const fs::path dir = fresh_scratch_dir("sigstop");
  {
    auto bus = transport::open_bus(kSpec);
    FcSilProcess fc_sil(CFN_FC_SIL, kSpec);
    BusLinkOptions o;
    o.peer_exited = [&fc_sil] { return fc_sil.exited(); };
    BusLink link(std::move(bus), o);
    struct Stopper : FcLink {
      FcLink* inner = nullptr;
      int pid = -1;
      std::thread waker;
      void begin_run(const fs::path& log) override { inner->begin_run(log); }
      FcResponse step(const FcRequest& r) override {
        if (r.step == 300) {
          ::kill(pid, SIGSTOP);
          waker = std::thread([p = pid] {
            std::this_thread::sleep_for(std::chrono::seconds(2));
            ::kill(p, SIGCONT);
          });
        }
        return inner->step(r);
      }
    } stopper;
    stopper.inner = &link;
    stopper.pid = fc_sil.pid();
    fly_to_time_limit(short_race(dir, "race"), stopper);
    if (stopper.waker.joinable()) stopper.waker.join();
    link.end_run();
    EXPECT_EQ(fc_sil.stop(), 0) << "fc_sil must end cleanly after the pause";
  }
  EXPECT_TRUE(expected == slurp(dir / "race.csv")) << "a 2 s SIGSTOP of fc_sil changed the flight";
}

// `cfn race --sil` as its own process, SIGSTOPped for 2 s in mid-race: the same flight log
// (and exit 0) as the same race flown in-process by `cfn race`.
TEST(SilUdp, HostStoppedForTwoSecondsFliesTheSameFlightAndExitsZero) {
  refuse_outside_private_namespace();
  const fs::path dir = fresh_scratch_dir("host-stop");
  const fs::path track = world::testing::write_small_loop_track(dir);
  const std::string cli = CFN_CLI;
  ASSERT_EQ(std::system((cli + " race --track " + track.string() + " --out " + (dir / "inproc").string() +
                         " > /dev/null").c_str()),
            0);
  const std::string sil = cli + " race --sil --track " + track.string() + " --out " + (dir / "sil").string() +
                          " --fc-sil " + CFN_FC_SIL + " > /dev/null 2>&1";
  pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", ("exec " + sil).c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));  // well into the race
  ASSERT_EQ(::kill(pid, SIGSTOP), 0);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_EQ(::kill(pid, SIGCONT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const std::string a = slurp(dir / "inproc" / "small-loop-pid1.csv");
  ASSERT_GT(a.size(), 1000U);
  EXPECT_TRUE(a == slurp(dir / "sil" / "small-loop-pid1.csv")) << "a 2 s SIGSTOP of the host changed the flight";
}

TEST(SilUdp, TwoRacesOnDifferentGroupsInOneNamespaceDoNotMix) {
  refuse_outside_private_namespace();
  const std::string expected = reference_log("two", false);
  const std::string spec_a = "udp://239.74.163.21:43400", spec_b = "udp://239.74.163.22:43400";
  const fs::path dir_a = fresh_scratch_dir("two-a"), dir_b = fresh_scratch_dir("two-b");
  auto race = [](const std::string& spec, const fs::path& dir) {
    auto bus = transport::open_bus(spec);
    FcSilProcess fc_sil(CFN_FC_SIL, spec);
    BusLinkOptions o;
    o.peer_exited = [&fc_sil] { return fc_sil.exited(); };
    BusLink link(std::move(bus), o);
    fly_to_time_limit(short_race(dir, "race"), link);
    EXPECT_EQ(link.bus().stats().dropped_other_group, 0U) << "IP_MULTICAST_ALL off: nothing foreign arrives";
  };
  std::thread a([&] { race(spec_a, dir_a); });
  std::thread b([&] { race(spec_b, dir_b); });
  a.join();
  b.join();
  EXPECT_TRUE(expected == slurp(dir_a / "race.csv")) << "race A heard race B";
  EXPECT_TRUE(expected == slurp(dir_b / "race.csv")) << "race B heard race A";
}

std::string run_python(const std::string& cmd, FILE** keep = nullptr) {
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return "";
  if (keep != nullptr) {  // read the first line only, leave it running
    char line[256] = {};
    if (std::fgets(line, sizeof line, p) == nullptr) line[0] = 0;
    *keep = p;
    return line;
  }
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  ::pclose(p);
  return out;
}

TEST(SilUdp, PythonCanRecordsTheSilBusAndTheDecoderReadsIt) {
  refuse_outside_private_namespace();
  const fs::path dir = fresh_scratch_dir("python");
  const fs::path py_log = dir / "python-can.log";
  FILE* recorder = nullptr;
  const std::string ready = run_python(std::string("/usr/bin/python3 ") + CFN_SIL_TEST_DIR +
                                           "/python_can_record.py 239.74.163.2 43113 " +
                                           py_log.string() + " 1.0",
                                       &recorder);
  ASSERT_EQ(ready, "READY\n");
  {
    auto bus = transport::open_bus(kSpec);
    FcSilProcess fc_sil(CFN_FC_SIL, kSpec);
    BusLink link(std::move(bus));
    // python-can reads every datagram in Python; at full lockstep speed (~15 000 frames/s) its
    // socket buffer overflows on a loaded machine, so this race is held to real time.
    struct RealTime : FcLink {
      FcLink* inner = nullptr;
      void begin_run(const fs::path& log) override { inner->begin_run(log); }
      FcResponse step(const FcRequest& r) override {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        return inner->step(r);
      }
    } real_time;
    real_time.inner = &link;
    fly_to_time_limit(short_race(dir, "sil"), real_time);
  }
  char line[256] = {};
  ASSERT_NE(std::fgets(line, sizeof line, recorder), nullptr);
  EXPECT_EQ(::pclose(recorder), 0);
  // python-can saw every frame of the race (plus fc_sil's announces before and after it).
  const std::string recorded = slurp(dir / "sil.candump.log");
  const std::size_t race_frames = static_cast<std::size_t>(std::count(recorded.begin(), recorded.end(), '\n'));
  std::ifstream in(py_log);
  std::ostringstream decoded;
  const transport::DecodeSummary s = transport::decode_log(in, py_log.string(), decoded);
  EXPECT_GE(s.frames, race_frames);
  EXPECT_EQ(s.undecodable, 0U);
  EXPECT_EQ(s.rx.crc_error, 0U);
  EXPECT_NE(decoded.str().find("ClockTick subject=100 src=1 tid=0 step=0"), std::string::npos);
  EXPECT_NE(decoded.str().find("MotorCommand subject=200 src=10"), std::string::npos);
  EXPECT_NE(decoded.str().find("step_echo=749"), std::string::npos);

  // And python-can reads the project's own recording, every line a CAN FD 29-bit frame.
  const std::string out = run_python(std::string("/usr/bin/python3 ") + CFN_SIL_TEST_DIR +
                                     "/python_can_read.py " + (dir / "sil.candump.log").string());
  EXPECT_EQ(out, "FRAMES " + std::to_string(race_frames) + " " + std::to_string(race_frames) + "\n");
}

}  // namespace
}  // namespace cfn::bridge
