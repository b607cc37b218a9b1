// A sweep of `cfn learn` (docs/cluster.md): axes of learn options (`--vary k2=25,50,100`), their
// cartesian product as configurations (the first axis outermost), every configuration learned
// once per seed. One job per configuration and seed, job index = configuration × seeds + seed;
// its outputs go to <sweep>/<configuration>/seed-<s>/ and its result row (what was learned and
// how the float CFN then flies the evaluation tracks) into the sweep's job file, kind
// "cfn-learn-sweep" (host_sim/eval/job_file.hpp). The summary table has a row per configuration.
#pragma once

#include "host_sim/eval/job_file.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace cfn::eval {

inline constexpr const char* kSweepKind = "cfn-learn-sweep";
inline constexpr const char* kSweepStem = "jobs";  // <sweep>/jobs.tsv, <sweep>/jobs-K-of-N.tsv

struct SweepAxis {
  std::string name;                 // a cfn learn option without its dashes: k2, lr, dropout, ...
  std::vector<std::string> values;  // as given
};

// "name=v1,v2,..."; throws JobFileError on a missing '=', an empty name or value, or a name
// outside [a-z0-9-].
SweepAxis parse_axis(const std::string& text);

struct SweepJob {
  std::size_t index = 0, config = 0;
  std::vector<std::pair<std::string, std::string>> settings;  // (axis, value), in axis order
  uint64_t seed = 1;
};

class Sweep {
 public:
  // description: every base option of the learning run, one canonical text (part of the
  // fingerprint, with the seeds and axes); extra_hash: the input files' bytes.
  Sweep(std::vector<SweepAxis> axes, std::vector<uint64_t> seeds, const std::string& description,
        uint64_t extra_hash);
  const std::vector<SweepJob>& jobs() const { return jobs_; }
  std::size_t configs() const { return configs_; }
  const std::string& fingerprint() const { return fingerprint_; }
  // "k1=1 k2=50"; "base" when there is no axis.
  std::string config_label(std::size_t config) const;
  // The configuration's folder name: "k1-1_k2-50" (characters outside [A-Za-z0-9.-] as '_').
  std::string config_dir(std::size_t config) const;
  std::string job_dir(const SweepJob& j) const;  // "<config_dir>/seed-<s>"
  std::string plan(const std::optional<Shard>& shard) const;
  JobFile job_file(const std::optional<Shard>& shard) const;

 private:
  std::vector<SweepAxis> axes_;
  std::vector<uint64_t> seeds_;
  std::vector<SweepJob> jobs_;
  std::size_t configs_ = 0;
  std::string fingerprint_;
};

// What one job learned and how it flew.
struct SweepResult {
  std::size_t index = 0;
  std::string config, model;  // label; model file relative to the sweep folder
  uint64_t seed = 1;
  std::size_t d_pid1 = 0, d_pid2 = 0, flushes = 0;
  long adam_steps = 0;
  double loss = 0.0;     // mean minibatch loss of the last episode
  double score = 0.0;    // mean gates fraction over the evaluation tracks
  double time_s = 0.0;   // mean race time over them
  int resets = 0;        // summed
  int full_tracks = 0;   // tracks with every gate passed
  int tracks = 0;
};

inline constexpr const char* kSweepColumns =
    "job\tconfig\tseed\tmodel\td_pid1\td_pid2\tflushes\tadam_steps\tloss\tscore\ttime_s\tresets\tfull_tracks\ttracks";
std::string format_sweep_result(const SweepResult& r);
SweepResult parse_sweep_result(const std::string& line);

// The summary (markdown): one row per configuration, means over its seeds (score also its
// lowest and highest), the best configuration marked: highest mean score, then lowest mean time.
std::string sweep_summary(const JobFile& merged);

}  // namespace cfn::eval
