// The grid of `cfn eval` as independent jobs (docs/cluster.md): one cell per condition × seed ×
// policy × track, in that nesting (the track innermost, so that the cells of one table row are
// consecutive). A cell is flown on its own (a fresh flight controller, its own seed), so its
// result row does not depend on which other cells ran in the same process: a shard K/N flies
// the cells i with i mod N = K, and the shards' rows merged are those of one run over the grid.
//
// Cell rows live in job files (host_sim/eval/job_file.hpp) of kind "cfn-eval-cells"; their
// header carries the tracks with their reference laps and the row labels, so that the results
// table is rebuilt from the file alone (eval_table_of).
#pragma once

#include "host_sim/eval/eval_table.hpp"
#include "host_sim/eval/job_file.hpp"
#include "host_sim/eval/policy.hpp"
#include "host_sim/eval/race.hpp"
#include "host_sim/eval/reference_lap.hpp"

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace cfn::eval {

inline constexpr const char* kEvalCellsKind = "cfn-eval-cells";
inline constexpr const char* kEvalCellsStem = "cells";  // <out>/cells.tsv, <out>/cells-K-of-N.tsv

// What defines the grid: everything that changes a cell's result.
struct EvalGridOptions {
  std::vector<std::filesystem::path> track_files;
  std::vector<std::string> policies;  // --policy texts (parse_policy)
  std::filesystem::path cfn_calib, end2end_calib;
  std::vector<std::string> conditions{"grass"};
  std::vector<uint64_t> seeds{1};
  bool perception = false;
  std::filesystem::path perception_model;  // "" = the compiled-in network
  int waypoint_filter_milli = 0;           // with perception: the waypoint filter's gain x 1000; 0 = off
  WaypointNoiseOptions waypoint_noise;     // on ground-truth waypoints (waypoint_noise.hpp); off by default
  TruthFrames truth_frames;                // with perception (race.hpp); off by default
  // A diagnostic (RaceOptions::host_perception_model): a float network on the host; "" = off.
  std::filesystem::path host_perception_model;
  std::string host_perception_arch = "spec";
  std::string camera_input = render::network_input_name(render::kShippedPerceptionInput);
  double camera_uptilt_deg = render::kShippedCameraUptiltDeg;  // RaceOptions::camera_uptilt_deg
  int camera_supersample = render::kShippedSupersample;        // RaceOptions::camera_supersample
  PhysicsStep physics = kDefaultPhysics;                       // RaceOptions::physics
  VehicleLimits limits;                    // for the reference laps
};

struct EvalCell {
  std::size_t index = 0;  // job index in the grid
  std::size_t row = 0;    // table row (condition × seed × policy)
  std::size_t track = 0;  // table column
  std::string condition;
  uint64_t seed = 1;
  std::size_t policy = 0;  // into EvalGridOptions::policies
};

class EvalGrid {
 public:
  // Loads the tracks and their reference laps and parses every policy: a malformed --policy
  // throws PolicyError (the user's error, not a row).
  explicit EvalGrid(EvalGridOptions options);

  const EvalGridOptions& options() const { return options_; }
  const std::vector<EvalCell>& cells() const { return cells_; }
  const std::vector<std::string>& track_names() const { return track_names_; }
  const PolicySpec& policy(std::size_t i) const { return specs_[i]; }
  std::string row_label(std::size_t row) const;
  std::string run_name(const EvalCell& c) const;  // flight log and plot file stem
  double plot_speed_scale_m_s() const { return scale_; }
  // FNV-1a over the options and the bytes of every input file (tracks, models, calibration
  // files), so that shards run against different inputs are refused at merge.
  const std::string& fingerprint() const { return fingerprint_; }

  // The job list (`cfn eval --plan`): a comment line, the column names, one line per cell (of the
  // shard when given).
  std::string plan(const std::optional<Shard>& shard) const;
  // An empty job file of this grid: its header, no rows.
  JobFile job_file(const std::optional<Shard>& shard) const;

 private:
  EvalGridOptions options_;
  std::vector<PolicySpec> specs_;
  std::vector<std::string> track_names_;
  std::vector<SpeedProfile> references_;
  std::vector<EvalCell> cells_;
  double scale_ = 5.0;
  std::string fingerprint_;
};

// One cell's outcome, as its row in the job file holds it.
struct CellRecord {
  enum class Status { Flown, Failed, NotLoaded };
  std::size_t index = 0;
  std::string row_label, track;
  uint64_t seed = 1;
  Status status = Status::Flown;
  std::string why_not;  // Failed: the race's error; NotLoaded: the policy's
  RaceResult result;    // Flown
};

inline constexpr const char* kCellColumns =
    "job\trow\ttrack\tseed\tstatus\twhy_not\tgates_passed\tgates_total\tresets\tcrashes\ttime_s\t"
    "mean_speed_m_s\tmax_speed_m_s\ton_track_fraction\tflight_log\tplot";

// Paths are written relative to out_dir (the folder the shards share) and read back against it.
std::string format_cell(const CellRecord& r, const std::filesystem::path& out_dir);
CellRecord parse_cell(const std::string& line, const std::filesystem::path& out_dir);

// Flies cells. Policies are loaded once per process (and a policy that does not load is
// reported once); every race gets a fresh flight controller.
class CellRunner {
 public:
  // networks.perception: the run-time perception network when the grid names one (the caller
  // loads the weights file), else null for the compiled-in one.
  CellRunner(const EvalGrid& grid, std::filesystem::path out_dir, const node::Networks& networks);
  ~CellRunner();
  CellRecord run(const EvalCell& cell);

 private:
  struct Loaded;
  const EvalGrid& grid_;
  std::filesystem::path out_dir_;
  node::Networks networks_;
  std::unique_ptr<Loaded> loaded_;
};

// The results table from a whole (merged or single-run) job file.
EvalTable eval_table_of(const JobFile& cells, const std::filesystem::path& out_dir);
double plot_scale_of(const JobFile& cells);

}  // namespace cfn::eval
