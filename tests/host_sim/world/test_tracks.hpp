// A small programmatic track for the world tests: a stadium whose bottom straight runs along
// +x at y = 0, z = 2 (points every 5 m from x = -30 to 30), with semicircle ends of radius 15.
// Gates (2 m x 2 m) sit on the bottom straight at x = 0 and x = 20 and on the top straight.
#pragma once

#include "host_sim/world/track.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace cfn::world::testing {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kHeight_m = 2.0;
inline constexpr double kEndRadius_m = 15.0;

inline Track stadium_track() {
  Track t;
  t.name = "stadium";
  t.laps = 2;
  t.corridor_half_width_m = 3.0;
  auto add = [&t](double x, double y, bool gate) {
    PathPoint p;
    p.pos = Eigen::Vector3d(x, y, kHeight_m);
    if (gate) p.gate = GateOpening{2.0, 2.0};
    t.path.push_back(p);
  };
  for (int i = 0; i <= 12; ++i) {  // bottom straight, eastwards: x = -30 .. 30
    const double x = -30.0 + 5.0 * i;
    add(x, 0.0, x == 0.0 || x == 20.0);
  }
  for (int i = 1; i < 6; ++i) {  // east end, counter-clockwise
    const double a = -kPi / 2 + kPi * i / 6;
    add(30.0 + kEndRadius_m * std::cos(a), kEndRadius_m + kEndRadius_m * std::sin(a), false);
  }
  for (int i = 0; i <= 12; ++i) {  // top straight, westwards
    const double x = 30.0 - 5.0 * i;
    add(x, 2 * kEndRadius_m, x == 0.0);
  }
  for (int i = 1; i < 6; ++i) {  // west end
    const double a = kPi / 2 + kPi * i / 6;
    add(-30.0 + kEndRadius_m * std::cos(a), kEndRadius_m + kEndRadius_m * std::sin(a), false);
  }
  return t;
}

// A one-lap loop of two gates as a cfn-track-1 file, written to `dir`/small-loop.json: for the
// race, episode, learner and SIL tests that fly a whole (short) race from a track file.
inline std::filesystem::path write_small_loop_track(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "small-loop.json";
  // Written beside it under this process's name, then renamed into place (atomic): ctest runs
  // tests of one fixture in parallel processes, and one must never read the file half written
  // by another.
  const std::filesystem::path part = dir / ("small-loop.json.part-" + std::to_string(::getpid()));
  std::ofstream(part) << R"({
    "format": "cfn-track-1", "name": "small-loop", "laps": 1, "corridor_half_width_m": 3.0,
    "path": [
      {"pos": [0.0, 0.0, 2.5]},
      {"pos": [12.0, 0.0, 2.5], "gate": {"width_m": 2.5, "height_m": 2.5}},
      {"pos": [22.0, 8.0, 2.5]},
      {"pos": [12.0, 16.0, 2.5], "gate": {"width_m": 2.5, "height_m": 2.5}},
      {"pos": [0.0, 16.0, 2.5]},
      {"pos": [-10.0, 8.0, 2.5]}
    ]})";
  std::filesystem::rename(part, file);
  return file;
}

}  // namespace cfn::world::testing
