// Race tracks in the `cfn-track-1` JSON format (docs/track-format.md), read by a strict loader.
//
// Units: metres, world frame ENU (x east, y north, z up = height above the ground).
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace cfn::world {

// A track file (or text) that is not a valid `cfn-track-1` track. what() names the source and
// the field, e.g. "tracks/x.json: path[3].gate.width_m: must be > 0, got -1".
class TrackError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr const char* kTrackFormat = "cfn-track-1";
inline constexpr int kDefaultLaps = 2;
inline constexpr std::size_t kMinPathPoints = 4;
// Consecutive path points closer than this make the spline's knot spacing degenerate.
inline constexpr double kMinPointSpacing_m = 0.5;

struct GateOpening {
  double width_m = 0.0;   // along the gate's `right` axis
  double height_m = 0.0;  // along the gate's `up` axis
};

struct PathPoint {
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();  // world, m
  std::optional<GateOpening> gate;                // a gate centred on this point, if any
};

struct Track {
  std::string name;                   // equals the file's stem for files in the repo
  int laps = kDefaultLaps;            // >= 1
  double corridor_half_width_m = 0.0; // > 0: on-track distance from the centerline
  std::vector<PathPoint> path;        // closed loop, >= 4 points, path[0] has no gate

  std::vector<Eigen::Vector3d> points() const;  // the path positions, in order
  int gate_count() const;                        // gates per lap
};

// Parses and validates a track; `source_name` prefixes every error message.
Track parse_track(std::string_view json_text, const std::string& source_name);

// Reads the file and parses it; also requires the file's stem to equal "name".
Track load_track(const std::filesystem::path& file);

// All `*.json` files directly in `dir`, sorted by file name.
std::vector<std::filesystem::path> list_track_files(const std::filesystem::path& dir);

// What a command's --track argument names: that file, or every track file of that folder
// (sorted), or a comma-separated list of such files and folders, concatenated in the order
// given (e.g. "host_sim/tracks/gen-train,host_sim/tracks/train"). Throws TrackError if one
// does not exist, a folder holds no track file, or a track file appears twice.
std::vector<std::filesystem::path> resolve_track_files(const std::filesystem::path& file_or_dir);

}  // namespace cfn::world
