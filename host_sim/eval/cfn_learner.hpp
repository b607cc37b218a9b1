// The Controller Fusion Network learned online by trajectory filtering: the paper's
// Algorithm 1 (Müller, Li et al. 2019) on the Episode loop, `cfn learn` (docs/training.md,
// "Online learning").
//
// Who flies, who labels. The firmware core flies every episode in its Cfn mode, and its Cfn
// slot (pilot::NetworkLink) is bound to a host object (LearnerSlot). The slot receives the
// pilot input exactly as the core built it (the quantized waypoints, attitude and velocity of
// the wire messages) and answers with:
//   - teacher episodes: the sticks of the core's own PID1 / PID2 (pilot::pilot_for on the
//     core's PilotBank), so the flight is bit-for-bit what the firmware's Pid1 / Pid2 mode flies;
//   - exploration episodes: the host's float CFN on that input plus Ornstein-Uhlenbeck noise;
//   - evaluation flights: the float CFN alone (dropout off, no noise).
// Whatever flies, the slot also computes both teachers' sticks on that same input: the labels
// mu_i(s). Why a slot and not a "host sticks" message: the core stays a pure step function with
// no new mode or wire message, and the labels come from the very code and integers the firmware
// runs (the same slot a compiled int8 CFN sits in on the real node).
//
// Control tick: 60 Hz, the camera rate: each firmware exchange that carries a new set of
// waypoints (ground truth) or a camera frame (perception). Per tick the active controller's
// pair (s, mu_i(s)) enters its TemporaryBuffer B_i (k = 1 for PID1, 50 for PID2 by default;
// 50 ticks = 0.83 s); while the vehicle stays on track, pairs beyond the newest k move into D.
// Leaving the track (Episode: crashed, on the ground, out of the corridor, the next gate's
// plane crossed outside its opening, the referee's gate timeout) flushes the buffer: none of
// it enters D; the vehicle is put back on the track (Episode::put_back_on_track) and the same
// controller flies on, so every part of a track is reached. An episode is one race (2 laps,
// the referee's protocol) or its time limit. A finished race moves the whole buffer into D
// (its pairs led to the finish); an episode cut by its time limit drops its buffer.
// Every tick with |D| >= batch: one Adam step on a minibatch drawn uniformly from D, weighted L1.
//
// Schedule (episode n = 0, 1, ...; T training tracks in sorted file order): track n mod T;
// n < explore_episodes: exploration for explore_time_s (CFN + OU noise flies, PID1 labels into
// B_1; the noise restarts from 0 each exploration episode); after that
// teachers by sweeps over the tracks: PID1 for sweep 0, PID2 for sweep 1, PID1, ... (sweep =
// (n - explore_episodes) div T); the last cfn_episodes (0 by default) are CFN-flown.
//
// CFN-flown episodes (our extension, not in the paper: docs/training.md says why). The float
// CFN flies in eval mode, so D learns the states the CFN itself reaches; the trajectory filter
// decides each tick's label by what followed it: every tick enters a buffer of k_cfn ticks
// (learn::OutcomeBuffer) with both PID2's sticks (the aggressive teacher) and PID1's (the
// conservative one). While the flight stays on track, the ticks beyond the newest k_cfn move
// into D with PID2's label; when the track is left, the buffered stretch (the last k_cfn
// ticks, the ones that led off) enters D with PID1's label. So where flying fast kept the CFN on track it learns PID2,
// where it left the track within k_cfn ticks it learns PID1. Each exit-labelled pair enters D
// exit_copies (w) times: on the L1 loss, a state whose passes left the track more often than
// about 1 in (w + 1) learns PID1's sticks, so w is the risk the CFN is taught to accept.
//
// Input normalisation: the network sees (s - mean) / std per input, mean and std the running
// statistics of the pairs in D, frozen once |D| reaches norm_freeze. The saved model has the
// normalisation folded into its first layer (W' = W / std, b' = b - W' mean), so export and the
// firmware see a plain cfn_net on the raw inputs.
//
// Deterministic from the seed: init, dropout masks, minibatches and noise all come from
// SplitMix64 generators derived from it; simulated time only.
#pragma once

#include "host_sim/eval/episode.hpp"
#include "host_sim/eval/race.hpp"
#include "host_sim/learn/adam.hpp"
#include "host_sim/learn/weight_average.hpp"
#include "host_sim/learn/model.hpp"
#include "host_sim/learn/trajectory_filter.hpp"
#include "firmware/core/pilot/racing_pilot.hpp"
#include "firmware/core/pilot/waypoint_filter.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cfn::eval {

enum class WaypointInput { Perception, GroundTruth };
// The one place the default waypoint source of `cfn learn` is chosen: the firmware's trained
// perception network (firmware/weights), as the paper learns on perceived waypoints. The
// shipped CFN was learned on ground truth (docs/training.md says why and what it flies).
inline constexpr WaypointInput kDefaultLearnWaypoints = WaypointInput::Perception;

struct LearnOptions {
  std::vector<std::filesystem::path> tracks;  // the training tracks, in schedule order
  int episodes = 35;                          // 7 exploration + 4 teacher sweeps of 7
  int explore_episodes = 7;
  double episode_time_limit_s = 240.0;        // a race ends earlier (2 laps)
  double explore_time_s = 20.0;               // simulated seconds per exploration episode
  std::array<std::size_t, 2> k{1, 50};        // buffer lengths (ticks) of PID1, PID2
  bool no_buffer = false;                     // every pair straight into D
  // The last cfn_episodes of the schedule are flown by the CFN itself (see the header), their
  // ticks labelled through a buffer of k_cfn ticks (120 = 2 s).
  int cfn_episodes = 0;
  std::size_t k_cfn = 120;
  int exit_copies = 1;  // each PID1-labelled exit pair enters D this many times
  // Minibatches half from PID1's pairs, half from PID2's (PairDatabase::sample_balanced) rather
  // than uniform over D, where PID1's pairs outnumber PID2's about 3 : 1.
  bool balance_teachers = false;
  // The teachers' gains: the firmware's pilots, or a retuned one (`--pid1-gains`,
  // `--pid2-gains`, host_sim/eval/pilot_gains.hpp). They fly the teacher episodes and label
  // every pair.
  pilot::RacingPilotGains pid1_gains = pilot::default_pid1_gains();
  pilot::RacingPilotGains pid2_gains = pilot::default_pid2_gains();
  WaypointInput waypoints = kDefaultLearnWaypoints;
  PhysicsStep physics = kDefaultPhysics;  // the episodes' physics (RaceOptions::physics)
  // With perception waypoints: the firmware node's waypoint filter (the firmware's default).
  pilot::WaypointFilterConfig perception_filter{};
  float lr = 1e-3f;
  int batch = 64;
  double dropout = 0.1;  // on the spec's dropout_after layer (layer 2); 0.1 measured best (docs/training.md)
  // Weighted L1 per stick (T, A, E, R): T spans [0, 1], the others [-1, 1]; weight 2 on T
  // gives each stick's full range the same say.
  std::array<float, 4> loss_weights{2.0f, 1.0f, 1.0f, 1.0f};
  double ou_theta_per_s = 2.0;                            // mean reversion, 1/s
  std::array<double, 4> ou_sigma{0.15, 0.4, 0.4, 0.4};    // per stick (T, A, E, R), 1/sqrt(s)
  std::size_t norm_freeze = 5000;
  // Gaussian noise of this standard deviation added to every normalised input of each
  // minibatch (labels unchanged): the learned function may not change much within sigma
  // input standard deviations, which smooths sharp switches (docs/training.md, "Input noise").
  // 0: none (and no random numbers drawn, so older runs reproduce).
  double input_noise = 0.0;
  // Keep an exponential moving average of the weights with this decay per Adam step
  // (learn::WeightAverage), beside the trained weights; 0: none. Training is unchanged by it.
  double average_decay = 0.0;
  uint64_t seed = 1;
  std::filesystem::path checkpoint_dir;                   // empty: no checkpoints
  int checkpoint_every = 0;                               // episodes; 0: none
  bool show_progress = true;
};

struct EpisodeReport {
  int episode = 0;
  std::string track, controller;  // "explore", "pid1", "pid2"
  double gates_fraction = 0.0;    // gates passed / total before the episode ended
  double time_s = 0.0;
  bool finished = false;                // the race ended (else the time limit)
  std::array<int, 6> leaves{};          // times the track was left, by LeaveReason
  std::size_t episode_flushes = 0;
  std::size_t ticks = 0;
  std::array<std::size_t, 2> d_size{};  // |D| per controller after the episode
  std::size_t flushes = 0, flushed_pairs = 0;  // totals so far
  std::size_t exit_labelled = 0;        // CFN-flown pairs that entered D with PID1's label, so far
  float loss = 0.0f;                    // mean minibatch loss of the episode's Adam steps
  long adam_steps = 0;                  // total so far
};

// Running input statistics (Welford), frozen at a size.
struct InputNormalizer {
  std::array<double, spec::cfn_net::kInputs> mean{}, m2{};
  std::size_t count = 0;
  bool frozen = false;
  void add(const std::array<float, spec::cfn_net::kInputs>& s);
  float std_of(std::size_t j) const;
  Eigen::MatrixXf apply(const Eigen::MatrixXf& rows) const;  // rows = samples
};

class CfnLearner {
 public:
  explicit CfnLearner(LearnOptions options);
  ~CfnLearner();

  // Runs every episode of the schedule. The callback sees each finished episode.
  void run(const std::function<void(const EpisodeReport&)>& on_episode = {});

  // The learned network on raw inputs (normalisation folded in), named "cfn".
  learn::NetworkWeights weights() const;
  // The same for the moving average of the weights (LearnOptions::average_decay; throws
  // std::logic_error when none is kept or no Adam step was taken).
  learn::NetworkWeights averaged_weights() const;
  const learn::PairDatabase& database() const { return d_; }
  const std::vector<EpisodeReport>& reports() const { return reports_; }

 private:
  struct Impl;
  LearnOptions opt_;
  learn::Model model_;
  learn::Adam adam_;
  std::optional<learn::WeightAverage> average_;
  learn::Rng batch_rng_;
  learn::Rng input_noise_rng_;
  InputNormalizer norm_;
  learn::PairDatabase d_;
  std::vector<EpisodeReport> reports_;
  friend struct Impl;
};

// Folds the normalisation into the first layer (see above).
learn::NetworkWeights fold_normalisation(const learn::NetworkWeights& w, const InputNormalizer& n);

// Eval-mode flight of a float CFN (no dropout, no noise) through the firmware's Cfn slot:
// one full race (the referee's protocol). options.pilot is set to "cfn".
RaceResult fly_float_cfn(const learn::NetworkWeights& weights, RaceOptions options,
                         const pilot::WaypointFilterConfig& perception_filter = {});

}  // namespace cfn::eval
