// One race: a track flown by the firmware (through an FcLink) in the Simbody simulator, judged
// by the referee, in lockstep on simulated time: physics at 1 kHz, firmware at 500 Hz, camera
// at 60 Hz. Writes the flight log (CSV) and the top-down trajectory plot (PNG).
#pragma once

#include "host_sim/bridge/fc_link.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

namespace cfn::eval {

struct RaceOptions {
  std::filesystem::path track_file;
  std::string pilot = "pid1";         // pid1 | pid2 | cfn
  std::string condition = "grass";    // camera condition (used when the camera runs)
  bool camera = false;                // render the onboard camera at 60 Hz
  std::filesystem::path out_dir = "out";
  std::string run_name;               // default: <track>-<pilot>
  double time_limit_s = 600.0;        // safety net; the referee ends a race long before
  uint64_t seed = 1;
  bool show_progress = true;          // only ever drawn on a terminal
};

struct RaceResult {
  std::string track, pilot;
  int gates_passed = 0, gates_total = 0, resets = 0, crashes = 0;
  double time_s = 0.0;
  double score() const { return gates_total ? double(gates_passed) / gates_total : 0.0; }
  double mean_speed_m_s = 0.0, max_speed_m_s = 0.0;
  double on_track_fraction = 0.0;
  std::filesystem::path flight_log, plot;
  double wall_s = 0.0;  // for the real-time factor only; never part of the result rows
};

// Flies the race; `link` is the flight controller (in-process or over the bus).
RaceResult run_race(const RaceOptions& options, bridge::FcLink& link);

// The standard result row: `track  pilot  score  passed/total  time  resets`.
std::string result_header();
std::string result_row(const RaceResult& r);

}  // namespace cfn::eval
