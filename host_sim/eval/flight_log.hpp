// The flight log of one race: a CSV row per firmware step (time, pose, velocity, sticks,
// motor commands, the firmware's mode and failsafe flags, the referee's gate events, the
// on-track flag).
//
// Rows are written as they come and the file is flushed when the log closes, also when the
// race ends with an error, so what was flown is never lost. A log that did not reach the end
// of the race says so in its last line (`# incomplete: <reason>`), so a partial file never
// pretends to be whole.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace cfn::eval {

struct FlightLogRow {
  uint64_t time_us = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // body → world
  Eigen::Vector3d velocity_world_m_s = Eigen::Vector3d::Zero();
  std::array<double, 4> sticks{};  // T, A, E, R
  std::array<double, 4> motors{};
  std::string event;  // "" or e.g. "pass:3", "miss:4", "crash", "finish"
  bool on_track = true;
  int mode = 0;  // firmware mode as reported in telemetry
  uint32_t failsafe_flags = 0;  // the core's failsafe flags in that telemetry (fc::kFlag* bits)
};

class FlightLog {
 public:
  explicit FlightLog(const std::filesystem::path& path);
  ~FlightLog();
  FlightLog(const FlightLog&) = delete;
  FlightLog& operator=(const FlightLog&) = delete;

  void write(const FlightLogRow& row);
  // A "# text" line (readers skip lines that start with '#').
  void comment(const std::string& text);
  // Marks the log complete and closes it. Without this call the destructor marks it incomplete.
  void close_complete();
  void close_incomplete(const std::string& reason);
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  bool closed_ = false;
};

}  // namespace cfn::eval
