// `cfn learn`: the CFN learned online by trajectory filtering (the paper's Algorithm 1,
// host_sim/eval/cfn_learner.hpp, docs/training.md "Online learning"). Writes the model file
// (normalisation folded in), optionally the CFN calibration inputs for `cfn export --calib`,
// and with --eval flies the float CFN (eval mode) on the training tracks and prints the rows.
#include "host_sim/eval/cfn_learner.hpp"
#include "host_sim/eval/dataset_recorder.hpp"
#include "host_sim/learn/model_file.hpp"
#include "host_sim/world/track.hpp"
#include "tools/cfn/registry.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

namespace {

namespace fs = std::filesystem;
using namespace cfn;

struct LearnArgs {
  std::string tracks = "host_sim/tracks/train";
  std::string out;
  std::string calib_out;
  int calib_count = 256;
  std::string eval_dir;  // fly the float CFN on the training tracks afterwards, logs here
  std::string waypoints = eval::kDefaultLearnWaypoints == eval::WaypointInput::Perception ? "perception"
                                                                                         : "ground-truth";
  eval::LearnOptions o;
};

void run_learn(LearnArgs a) {
  if (a.waypoints == "perception") {
    a.o.waypoints = eval::WaypointInput::Perception;
  } else if (a.waypoints == "ground-truth") {
    a.o.waypoints = eval::WaypointInput::GroundTruth;
  } else {
    throw std::runtime_error("--waypoints '" + a.waypoints + "': expected perception or ground-truth");
  }
  if (!(a.o.dropout >= 0.0 && a.o.dropout < 1.0)) throw std::runtime_error("--dropout must be in [0, 1)");
  a.o.tracks = world::resolve_track_files(a.tracks);
  std::printf("learn: %zu tracks, %d episodes (%d exploring), k = %zu / %zu ticks at %llu Hz%s, %s waypoints, "
              "dropout %.2f, lr %g, batch %d%s, seed %llu\n",
              a.o.tracks.size(), a.o.episodes, a.o.explore_episodes, a.o.k[0], a.o.k[1],
              static_cast<unsigned long long>(eval::kCameraHz), a.o.no_buffer ? " (no buffer)" : "",
              a.waypoints.c_str(), a.o.dropout, static_cast<double>(a.o.lr), a.o.batch,
              a.o.balance_teachers ? " (balanced across teachers)" : "", static_cast<unsigned long long>(a.o.seed));
  std::fflush(stdout);
  eval::CfnLearner learner(a.o);
  learner.run([](const eval::EpisodeReport& r) {
    std::printf("episode %3d  %-28s %-7s gates %5.1f %%  %6.1f s%s  left track %3zu x  |D| pid1 %6zu pid2 %6zu  "
                "flushes %4zu (%zu pairs)  loss %.4f\n",
                r.episode + 1, r.track.c_str(), r.controller.c_str(), 100.0 * r.gates_fraction, r.time_s,
                r.finished ? "" : " (limit)", r.episode_flushes, r.d_size[0], r.d_size[1], r.flushes,
                r.flushed_pairs, static_cast<double>(r.loss));
    std::fflush(stdout);
  });
  const learn::NetworkWeights w = learner.weights();
  if (!fs::path(a.out).parent_path().empty()) fs::create_directories(fs::path(a.out).parent_path());
  learn::write_model_file(w, std::vector<spec::Layer>(spec::cfn_net::kLayers.begin(), spec::cfn_net::kLayers.end()),
                          a.out);
  std::printf("wrote %s (%zu pairs in D, %ld Adam steps)\n", a.out.c_str(), learner.database().size(),
              learner.reports().empty() ? 0L : learner.reports().back().adam_steps);
  if (!a.calib_out.empty()) {
    learn::Dataset d(spec::cfn_net::kInputs, spec::kStickValues);
    for (const auto& p : learner.database().pairs()) {
      d.append(std::vector<float>(p.state.begin(), p.state.end()), std::vector<float>(p.sticks.begin(), p.sticks.end()));
    }
    if (d.empty()) throw std::runtime_error("--calib-out " + a.calib_out + ": the database D is empty");
    eval::write_calibration_inputs(d, static_cast<std::size_t>(a.calib_count), a.calib_out);
    std::printf("wrote %s (CFN calibration inputs from D)\n", a.calib_out.c_str());
  }
  if (!a.eval_dir.empty()) {
    std::printf("%s\n", eval::result_header().c_str());
    for (const auto& track : a.o.tracks) {
      eval::RaceOptions ro;
      ro.track_file = track;
      ro.out_dir = a.eval_dir;
      ro.perception = a.o.waypoints == eval::WaypointInput::Perception;
      ro.run_name = track.stem().string() + "-cfn-float";
      auto r = eval::fly_float_cfn(w, ro);
      r.pilot = "cfn (float)";
      std::printf("%s\n", eval::result_row(r).c_str());
      std::fflush(stdout);
    }
  }
}

void register_learn_commands(CLI::App& app) {
  auto a = std::make_shared<LearnArgs>();
  auto* c = app.add_subcommand("learn", "learn the CFN online by trajectory filtering (Algorithm 1)");
  c->add_option("--tracks", a->tracks, "track file or folder (the training tracks)");
  c->add_option("--out", a->out, "model file to write (.cfnm, normalisation folded in)")->required();
  c->add_option("--calib-out", a->calib_out, "also write CFN calibration inputs from D (cfn export --calib)");
  c->add_option("--calib-count", a->calib_count, "calibration inputs to write")->check(CLI::PositiveNumber);
  c->add_option("--episodes", a->o.episodes, "episodes in all")->check(CLI::PositiveNumber);
  c->add_option("--explore-episodes", a->o.explore_episodes, "first episodes flown by CFN + OU noise");
  c->add_option("--episode-time-limit", a->o.episode_time_limit_s, "simulated seconds per episode at most")
      ->check(CLI::PositiveNumber);
  c->add_option("--explore-time", a->o.explore_time_s, "simulated seconds per exploration episode")
      ->check(CLI::PositiveNumber);
  c->add_option("--k1", a->o.k[0], "PID1 buffer length (ticks)");
  c->add_option("--k2", a->o.k[1], "PID2 buffer length (ticks)");
  c->add_flag("--no-buffer", a->o.no_buffer, "every pair straight into D (the ablation)");
  c->add_flag("--balance-teachers", a->o.balance_teachers,
              "minibatches half from PID1's pairs, half from PID2's (else uniform over D)");
  c->add_option("--waypoints", a->waypoints, "perception | ground-truth");
  c->add_option("--lr", a->o.lr, "Adam learning rate")->check(CLI::PositiveNumber);
  c->add_option("--batch", a->o.batch, "minibatch size")->check(CLI::PositiveNumber);
  c->add_option("--dropout", a->o.dropout, "dropout rate on layer 2 (0: none)");
  c->add_option("--ou-theta", a->o.ou_theta_per_s, "OU mean reversion (1/s)")->check(CLI::PositiveNumber);
  c->add_option("--norm-freeze", a->o.norm_freeze, "|D| at which the input normalisation freezes");
  c->add_option("--seed", a->o.seed, "init, dropout, minibatch, noise and camera seed");
  c->add_option("--checkpoint-dir", a->o.checkpoint_dir, "write model snapshots here");
  c->add_option("--checkpoint-every", a->o.checkpoint_every, "episodes between snapshots");
  c->add_option("--eval", a->eval_dir, "afterwards fly the float CFN on the tracks (flight logs here)");
  c->callback([a] { run_learn(*a); });
}

const cfn::cli::Registrar registrar{&register_learn_commands};

}  // namespace
