// Top-down picture of a flight: the corridor, the gates, and the trajectory coloured by speed
// (blue slow to red fast, as in the paper's figures), with a colour bar and the score.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace cfn::eval {

struct PlotTrack {
  std::vector<Eigen::Vector3d> centerline;  // closed loop, densely sampled
  double corridor_half_width_m = 3.0;
  struct GateBar { Eigen::Vector3d left, right; int index; };
  std::vector<GateBar> gates;  // the opening's edges, seen from above
};

struct PlotSample {
  Eigen::Vector3d position_m;
  double speed_m_s;
  bool on_track;
};

struct PlotMarks {
  std::vector<Eigen::Vector3d> missed_gates;  // drawn as crosses
  std::vector<Eigen::Vector3d> crashes;       // drawn as circles
};

// The speed colours: kSpeedBins bins of the JET map over [0, scale] (faster is clamped to the
// last bin); BGR as OpenCV stores it.
inline constexpr int kSpeedBins = 32;
int speed_bin(double speed_m_s, double scale_m_s);
std::array<uint8_t, 3> speed_colour_bgr(double speed_m_s, double scale_m_s);

// Writes a PNG; the colour scale runs from 0 to speed_scale_m_s, or when that is 0 to
// max(speed) rounded up to 5 m/s (give one scale to compare plots, as `cfn eval` does).
// Throws std::runtime_error naming the path if the file cannot be written.
void write_trajectory_png(const std::filesystem::path& path, const PlotTrack& track,
                          const std::vector<PlotSample>& samples, const PlotMarks& marks,
                          const std::string& title, double speed_scale_m_s = 0.0);

}  // namespace cfn::eval
