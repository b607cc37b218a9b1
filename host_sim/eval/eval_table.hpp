// The results table of `cfn eval` in the paper's Table 2 shape: one row per policy, one column
// per track (score · time · resets) and the averages, with the reference row (the time-optimal
// flight along the centerline, host_sim/eval/reference_lap.hpp) on top. A policy that could not
// fly (model absent, ...) keeps its row, which says why.
#pragma once

#include "host_sim/eval/race.hpp"

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace cfn::eval {

struct EvalEntry {
  bool flown = false;
  std::string why_not;  // when not flown
  RaceResult result;
};

struct EvalRow {
  std::string policy;
  std::string why_not;            // non-empty: the policy did not load (no cell was flown)
  std::vector<EvalEntry> tracks;  // one per EvalTable::tracks when loaded
};

struct EvalTable {
  std::vector<std::string> tracks;
  std::vector<double> reference_time_s;      // per track
  std::vector<double> reference_max_speed;   // per track, m/s
  std::vector<EvalRow> rows;
};

// Markdown: header, the reference row, one row per policy, the average columns (score and time
// over the flown tracks, resets summed; "n/a" unless every track was flown).
std::string eval_markdown(const EvalTable& table);

// Seed groups: the rows of one policy flown, or learned, with several seeds, summarised across
// the seeds (a difference between two recipes is only worth reading against the spread of one
// recipe's seeds). A row whose policy ends in "-s<N>" (a model learned with seed N, the naming of
// docs/training.md) or " · seed <N>" (a race seed of the grid, `cfn eval --seeds`) is seed N of
// the group named by the rest; groups in the order of their first row. One row per group with at
// least two fully flown seeds: the seeds, each seed's average score, the mean, sample standard
// deviation, minimum and maximum of those, the mean of the seeds' average times, each seed's
// resets and their mean. A member with an unflown cell is left out and named. Then, for each
// (A, B) of pairs, the two groups paired by seed (recipes A and B learned or flown with the same
// seeds): each common seed's score difference A − B in points, their mean and sample standard
// deviation, on how many seeds A is ahead, tied (to the 0.1 point shown) or behind, and the
// resets difference. "" when there is neither a group of two seeds nor a pair.
std::string seed_group_markdown(const EvalTable& table,
                                const std::vector<std::pair<std::string, std::string>>& pairs = {});

// One picture of the whole table: a row per policy row, a column per track, each tile the cell's
// trajectory plot (scaled to one size), a grey tile saying why where a cell was not flown. Writes
// a PNG; throws std::runtime_error when a flown cell's plot cannot be read or the file written.
void write_trajectory_sheet(const EvalTable& table, const std::filesystem::path& file);

// Position difference of two flights of the same track at equal simulated times, from their
// flight logs (the firmware-step rows): RMS and max over the common time span (m).
struct TrajectoryDeviation {
  double rms_m = 0.0, max_m = 0.0, common_s = 0.0;
  double apart_1m_s = -1.0;  // first time they are more than 1 m apart; -1: never
};
TrajectoryDeviation trajectory_deviation(const std::filesystem::path& log_a, const std::filesystem::path& log_b);

}  // namespace cfn::eval
