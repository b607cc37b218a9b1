// Fault injection: the --inject parser, the decorator dropping exactly the named inputs from T
// on, and a short in-process race whose flight log shows the firmware's failsafe row by row.
#include "firmware/core/fc/flight_controller.hpp"
#include "host_sim/bridge/fault_injection.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/race.hpp"
#include "tests/support/scratch.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace cfn::bridge {
namespace {

namespace fs = std::filesystem;

TEST(FaultInjection, ParsesSeveralFaults) {
  const std::vector<Fault> f = parse_faults("imu-loss@2.5,estimate-loss@0,camera-loss@10,waypoints-loss@0.002");
  ASSERT_EQ(f.size(), 4U);
  EXPECT_EQ(f[0].kind, FaultKind::ImuLoss);
  EXPECT_EQ(f[0].at_us, 2500000U);
  EXPECT_EQ(f[1].kind, FaultKind::EstimateLoss);
  EXPECT_EQ(f[1].at_us, 0U);
  EXPECT_EQ(f[2].kind, FaultKind::CameraLoss);
  EXPECT_EQ(f[3].kind, FaultKind::WaypointsLoss);
  EXPECT_EQ(f[3].at_us, 2000U);
}

std::string parse_error(const std::string& text) {
  try {
    parse_faults(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(FaultInjection, BadItemsAreNamedWithWhatIsWrong) {
  EXPECT_EQ(parse_error("gps-loss@1"),
            "--inject 'gps-loss@1': unknown fault 'gps-loss' (expected imu-loss, estimate-loss, camera-loss or "
            "waypoints-loss)");
  EXPECT_EQ(parse_error("imu-loss"), "--inject 'imu-loss': expected KIND@T (e.g. imu-loss@2.5)");
  EXPECT_EQ(parse_error("imu-loss@x"), "--inject 'imu-loss@x': time 'x' is not a number of simulated seconds in [0, 1e6]");
  EXPECT_EQ(parse_error("imu-loss@-1"), "--inject 'imu-loss@-1': time '-1' is not a number of simulated seconds in [0, 1e6]");
  EXPECT_EQ(parse_error("imu-loss@1,"), "--inject 'imu-loss@1,': empty fault in the list");
}

class RecordingLink : public FcLink {
 public:
  FcResponse step(const FcRequest& r) override {
    seen.push_back(r);
    return {};
  }
  std::vector<FcRequest> seen;
};

TEST(FaultInjection, DropsOnlyTheNamedInputsFromTheirTimeOn) {
  RecordingLink inner;
  FaultInjectingLink link(inner, parse_faults("imu-loss@0.004,camera-loss@0.002"));
  const std::vector<uint8_t> frame(proto::kCameraPixels, 7);
  for (uint64_t t = 0; t <= 6000; t += 2000) {
    FcRequest r;
    r.time_us = t;
    r.camera_frame = &frame;
    std::array<Eigen::Vector3d, 5> waypoints;  // Eigen's default constructor leaves them unset
    waypoints.fill(Eigen::Vector3d::Zero());
    r.waypoints_body = waypoints;
    link.step(r);
  }
  ASSERT_EQ(inner.seen.size(), 4U);
  const bool imu[] = {true, true, false, false};
  const bool camera[] = {true, false, false, false};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(inner.seen[i].imu, imu[i]) << "step " << i;
    EXPECT_EQ(inner.seen[i].camera_frame != nullptr, camera[i]) << "step " << i;
    EXPECT_TRUE(inner.seen[i].estimate);               // not named: untouched
    EXPECT_TRUE(inner.seen[i].waypoints_body.has_value());
  }
}

struct LogRow {
  double t = 0;
  int mode = 0;
  unsigned flags = 0;
};

std::vector<LogRow> read_log(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
  size_t mode_col = 0, flags_col = 0;
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "mode") mode_col = i;
    if (header[i] == "flags") flags_col = i;
  }
  EXPECT_GT(flags_col, 0U) << "no flags column";
  std::vector<LogRow> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    rows.push_back({std::stod(cells[0]), std::stoi(cells[mode_col]), static_cast<unsigned>(std::stoul(cells[flags_col]))});
  }
  return rows;
}

TEST(FaultInjection, InProcessRaceLogShowsTheFailsafeRowByRow) {
  const fs::path dir = cfn::test_support::scratch_path("fault-injection");
  fs::remove_all(dir);
  eval::RaceOptions o;
  o.track_file = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/test/test-01-oval.json";
  o.out_dir = dir;
  o.run_name = "estimate-loss";
  o.time_limit_s = 1.5;
  o.time_limit_ends_race = true;
  o.show_progress = false;
  o.faults = parse_faults("estimate-loss@0.5");
  InProcessLink link;
  const eval::RaceResult r = eval::run_race(o, link);
  EXPECT_FALSE(r.finished);
  const std::vector<LogRow> rows = read_log(r.flight_log);
  ASSERT_EQ(rows.size(), 750U);
  for (const LogRow& row : rows) {
    if (row.t < 0.59) {  // before the loss is 100 ms old (+ one telemetry period)
      EXPECT_EQ(row.flags & fc::kFlagFailsafe, 0U) << "t " << row.t;
      EXPECT_EQ(row.mode, 1) << "t " << row.t;  // Armed
    } else if (row.t > 0.62) {
      EXPECT_NE(row.flags & fc::kFlagFailsafe, 0U) << "t " << row.t;
      EXPECT_NE(row.flags & fc::kFlagEstimateStale, 0U) << "t " << row.t;
      EXPECT_EQ(row.flags & fc::kFlagImuStale, 0U) << "t " << row.t;
      EXPECT_EQ(row.mode, 2) << "t " << row.t;  // Failsafe
    }
  }
}

}  // namespace
}  // namespace cfn::bridge
