// `cfn learn`: the CFN learned online by trajectory filtering (the paper's Algorithm 1,
// host_sim/eval/cfn_learner.hpp, docs/training.md "Online learning"). Writes the model file
// (normalisation folded in), optionally the CFN calibration inputs for `cfn export --calib`,
// and with --eval flies the float CFN (eval mode) on the training tracks and prints the rows.
#include "firmware/platform/posix/waypoint_filter_option.hpp"
#include "host_sim/eval/cfn_learner.hpp"
#include "host_sim/eval/dataset_recorder.hpp"
#include "host_sim/eval/learn_sweep.hpp"
#include "host_sim/eval/pilot_gains.hpp"
#include "host_sim/learn/model_file.hpp"
#include "host_sim/world/track.hpp"
#include "tools/cfn/physics_option.hpp"
#include "tools/cfn/registry.hpp"

#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

namespace {

namespace fs = std::filesystem;
using namespace cfn;

struct LearnArgs {
  std::string tracks = "host_sim/tracks/train";
  std::string out;
  std::string calib_out;
  std::string average_out;  // the moving average of the weights (LearnOptions::average_decay)
  int calib_count = 256;
  std::string eval_dir;  // fly the float CFN on the training tracks afterwards, logs here
  std::string waypoints = eval::kDefaultLearnWaypoints == eval::WaypointInput::Perception ? "perception"
                                                                                         : "ground-truth";
  eval::LearnOptions o;
  std::string pid1_gains, pid2_gains;  // the teachers' gain files, "" for the firmware's
  double waypoint_filter = sil::default_waypoint_filter_gain();  // with perception waypoints; 0 = off
};

// A sweep of learning runs (host_sim/eval/learn_sweep.hpp, docs/cluster.md).
struct SweepArgs {
  std::string dir;                  // --sweep DIR: the sweep's folder; "" = one learning run
  std::vector<std::string> vary;    // NAME=V1,V2,...
  std::vector<uint64_t> seeds{1};
  std::string eval_tracks;          // "" = the learning tracks (tune on the training tracks only)
  bool plan = false;
  std::string shard;
  bool resume = false;
};

// What one learning run learned.
struct LearnOutcome {
  eval::EpisodeReport last;
  std::size_t d_size = 0;
  learn::NetworkWeights weights;  // as written to the model file
};

// A CFN model file at `path`, its folder made first.
void write_cfn_model(const learn::NetworkWeights& w, const std::string& path) {
  if (!fs::path(path).parent_path().empty()) fs::create_directories(fs::path(path).parent_path());
  learn::write_model_file(w, std::vector<spec::Layer>(spec::cfn_net::kLayers.begin(), spec::cfn_net::kLayers.end()),
                          path);
}

LearnOutcome learn_once(LearnArgs a) {
  if (a.out.empty()) throw std::runtime_error("--out: the model file to write is required (or --sweep DIR)");
  if (a.waypoints == "perception") {
    a.o.waypoints = eval::WaypointInput::Perception;
  } else if (a.waypoints == "ground-truth") {
    a.o.waypoints = eval::WaypointInput::GroundTruth;
  } else {
    throw std::runtime_error("--waypoints '" + a.waypoints + "': expected perception or ground-truth");
  }
  a.o.perception_filter = sil::waypoint_filter_of(a.waypoint_filter, a.o.waypoints == eval::WaypointInput::Perception);
  if (!(a.o.dropout >= 0.0 && a.o.dropout < 1.0)) throw std::runtime_error("--dropout must be in [0, 1)");
  if (a.average_out.empty() != (a.o.average_decay == 0.0))
    throw std::runtime_error("--average-decay and --average-out go together (the decay of the average, the file it is written to)");
  a.o.tracks = world::resolve_track_files(a.tracks);
  std::printf("learn: %zu tracks, %d episodes (%d exploring), k = %zu / %zu ticks at %llu Hz%s, %s waypoints, "
              "dropout %.2f, input noise %.3g, lr %g, batch %d%s, %d CFN-flown (k %zu), seed %llu\n",
              a.o.tracks.size(), a.o.episodes, a.o.explore_episodes, a.o.k[0], a.o.k[1],
              static_cast<unsigned long long>(eval::kCameraHz), a.o.no_buffer ? " (no buffer)" : "",
              a.waypoints.c_str(), a.o.dropout, a.o.input_noise, static_cast<double>(a.o.lr), a.o.batch,
              a.o.balance_teachers ? " (balanced across teachers)" : "", a.o.cfn_episodes, a.o.k_cfn,
              static_cast<unsigned long long>(a.o.seed));
  for (const auto& [teacher, file] : {std::pair{"pid1", &a.pid1_gains}, std::pair{"pid2", &a.pid2_gains}})
    if (!file->empty()) std::printf("teacher %s: gains from %s\n", teacher, file->c_str());
  std::fflush(stdout);
  eval::CfnLearner learner(a.o);
  learner.run([](const eval::EpisodeReport& r) {
    std::string why;  // the ways the track was left, e.g. " (corridor 3, gate-plane-miss 1)"
    for (std::size_t i = 1; i < r.leaves.size(); ++i) {
      if (r.leaves[i] == 0) continue;
      why += (why.empty() ? " (" : ", ") + std::string(eval::leave_reason_name(static_cast<eval::LeaveReason>(i))) +
             " " + std::to_string(r.leaves[i]);
    }
    if (!why.empty()) why += ")";
    std::printf("episode %3d  %-28s %-7s gates %5.1f %%  %6.1f s%s  left track %3zu x%s  |D| pid1 %6zu pid2 %6zu  "
                "flushes %4zu (%zu pairs)  exit-labelled %zu  loss %.4f\n",
                r.episode + 1, r.track.c_str(), r.controller.c_str(), 100.0 * r.gates_fraction, r.time_s,
                r.finished ? "" : " (limit)", r.episode_flushes, why.c_str(), r.d_size[0], r.d_size[1], r.flushes,
                r.flushed_pairs, r.exit_labelled, static_cast<double>(r.loss));
    std::fflush(stdout);
  });
  LearnOutcome outcome;
  if (!learner.reports().empty()) outcome.last = learner.reports().back();
  outcome.d_size = learner.database().size();
  const learn::NetworkWeights w = learner.weights();
  outcome.weights = w;
  write_cfn_model(w, a.out);
  std::printf("wrote %s (%zu pairs in D, %ld Adam steps)\n", a.out.c_str(), outcome.d_size, outcome.last.adam_steps);
  if (!a.average_out.empty()) {
    write_cfn_model(learner.averaged_weights(), a.average_out);
    std::printf("wrote %s (the weights' moving average, decay %g per Adam step)\n", a.average_out.c_str(),
                a.o.average_decay);
  }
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
      ro.physics = a.o.physics;
      ro.run_name = track.stem().string() + "-cfn-float";
      auto r = eval::fly_float_cfn(w, ro, a.o.perception_filter);
      r.pilot = "cfn (float)";
      std::printf("%s\n", eval::result_row(r).c_str());
      std::fflush(stdout);
    }
  }
  return outcome;
}

void add_learn_options(CLI::App* c, LearnArgs* a) {
  c->add_option("--tracks", a->tracks, "track file or folder, or a comma-separated list of them (the training tracks)");
  c->add_option("--out", a->out, "model file to write (.cfnm, normalisation folded in)");
  c->add_option("--calib-out", a->calib_out, "also write CFN calibration inputs from D (cfn export --calib)");
  c->add_option("--calib-count", a->calib_count, "calibration inputs to write")->check(CLI::PositiveNumber);
  c->add_option("--average-decay", a->o.average_decay,
                "also keep a moving average of the weights, this decay per Adam step, in (0, 1); training is unchanged")
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--average-out", a->average_out, "with --average-decay: write the averaged model here (.cfnm)");
  c->add_option("--episodes", a->o.episodes, "episodes in all")->check(CLI::PositiveNumber);
  c->add_option("--explore-episodes", a->o.explore_episodes, "first episodes flown by CFN + OU noise");
  c->add_option("--episode-time-limit", a->o.episode_time_limit_s, "simulated seconds per episode at most")
      ->check(CLI::PositiveNumber);
  c->add_option("--explore-time", a->o.explore_time_s, "simulated seconds per exploration episode")
      ->check(CLI::PositiveNumber);
  c->add_option("--k1", a->o.k[0], "PID1 buffer length (ticks)");
  c->add_option("--k2", a->o.k[1], "PID2 buffer length (ticks)");
  c->add_flag("--no-buffer", a->o.no_buffer, "every pair straight into D (the ablation)");
  c->add_option("--cfn-episodes", a->o.cfn_episodes,
                "the last episodes flown by the CFN, labelled PID2 on track and PID1 before each exit");
  c->add_option("--k-cfn", a->o.k_cfn, "CFN-flown episodes' buffer length (ticks)");
  c->add_option("--exit-copies", a->o.exit_copies, "each PID1-labelled pair before an exit enters D this many times")
      ->check(CLI::PositiveNumber);
  c->add_flag("--balance-teachers", a->o.balance_teachers,
              "minibatches half from PID1's pairs, half from PID2's (else uniform over D)");
  // --pid1-gains / --pid2-gains: a teacher's gains read (and checked) from a pilot gain file.
  auto add_teacher_gains = [c](const char* flag, pilot::RacingPilotGains* gains, std::string* file,
                               pilot::RacingPilotGains (*firmware)(), const char* help) {
    c->add_option_function<std::string>(
        flag,
        [gains, file, firmware](const std::string& f) {
          *gains = eval::read_pilot_gains(f, firmware());
          *file = f;
        },
        help);
  };
  add_teacher_gains("--pid1-gains", &a->o.pid1_gains, &a->pid1_gains, &pilot::default_pid1_gains,
                    "teacher PID1's gains from this file, over the firmware's (host_sim/eval/pilot_gains.hpp)");
  add_teacher_gains("--pid2-gains", &a->o.pid2_gains, &a->pid2_gains, &pilot::default_pid2_gains,
                    "teacher PID2's gains from this file, over the firmware's");
  c->add_option("--waypoints", a->waypoints, "perception | ground-truth");
  sil::add_waypoint_filter_option(*c, a->waypoint_filter);
  c->add_option("--lr", a->o.lr, "Adam learning rate")->check(CLI::PositiveNumber);
  c->add_option("--batch", a->o.batch, "minibatch size")->check(CLI::PositiveNumber);
  c->add_option("--dropout", a->o.dropout, "dropout rate on layer 2 (0: none)");
  c->add_option("--ou-theta", a->o.ou_theta_per_s, "OU mean reversion (1/s)")->check(CLI::PositiveNumber);
  c->add_option("--norm-freeze", a->o.norm_freeze, "|D| at which the input normalisation freezes");
  c->add_option("--input-noise", a->o.input_noise,
                "std of Gaussian noise on the normalised minibatch inputs (0: none)");
  c->add_option("--seed", a->o.seed, "init, dropout, minibatch, noise and camera seed");
  cli::add_physics_option(*c, a->o.physics);
  c->add_option("--checkpoint-dir", a->o.checkpoint_dir, "write model snapshots here");
  c->add_option("--checkpoint-every", a->o.checkpoint_every, "episodes between snapshots");
  c->add_option("--eval", a->eval_dir, "afterwards fly the float CFN on the tracks (flight logs here)");
}

// Options a sweep sets per job, which an axis may not vary.
bool is_output_option(const std::string& name) {
  for (const char* n : {"out", "calib-out", "average-out", "checkpoint-dir", "checkpoint-every", "eval", "seed"}) {
    if (name == n) return true;
  }
  return false;
}

// One axis setting applied through the learn command's own options (their checks included).
void apply_setting(LearnArgs& a, const std::string& name, const std::string& value) {
  CLI::App app("sweep setting");
  add_learn_options(&app, &a);
  if (is_output_option(name)) throw std::runtime_error("--vary " + name + ": a sweep sets --" + name + " per job itself");
  if (!app.get_option_no_throw("--" + name)) throw std::runtime_error("--vary " + name + ": cfn learn has no option --" + name);
  try {
    app.parse("--" + name + "=" + value, false);
  } catch (const CLI::ParseError& e) {
    throw std::runtime_error("--vary " + name + "=" + value + ": " + e.what());
  }
}

// Every base option of a learning run as one text (the sweep's fingerprint).
std::string describe(const LearnArgs& a) {
  const auto& o = a.o;
  std::ostringstream d;
  d << "tracks " << a.tracks << "\nwaypoints " << a.waypoints << "\ncalib_count " << a.calib_count << "\nepisodes "
    << o.episodes << " explore " << o.explore_episodes << " limit " << o.episode_time_limit_s << " explore_time "
    << o.explore_time_s << "\nk " << o.k[0] << " " << o.k[1] << " no_buffer " << o.no_buffer << " balance "
    << o.balance_teachers << "\nlr " << o.lr << " batch " << o.batch << " dropout " << o.dropout << "\nloss_weights";
  for (float w : o.loss_weights) d << " " << w;
  d << "\nou " << o.ou_theta_per_s;
  for (double s : o.ou_sigma) d << " " << s;
  d << "\nnorm_freeze " << o.norm_freeze << "\n";
  if (o.cfn_episodes > 0)  // only then, so the sweeps made before these options keep their text
    d << "cfn_episodes " << o.cfn_episodes << " k_cfn " << o.k_cfn << " exit_copies " << o.exit_copies << "\n";
  if (o.input_noise > 0) d << "input_noise " << o.input_noise << "\n";  // likewise
  // Retuned teachers likewise only when they differ from the firmware's.
  const std::string pid1 = eval::format_pilot_gains(o.pid1_gains), pid2 = eval::format_pilot_gains(o.pid2_gains);
  if (pid1 != eval::format_pilot_gains(pilot::default_pid1_gains())) d << "pid1_gains\n" << pid1;
  if (pid2 != eval::format_pilot_gains(pilot::default_pid2_gains())) d << "pid2_gains\n" << pid2;
  return d.str();
}

uint64_t hash_tracks(const std::string& tracks, uint64_t h) {
  for (const auto& f : world::resolve_track_files(tracks)) h = eval::fnv1a_file(f, eval::fnv1a(f.filename().string(), h));
  return h;
}

// `cfn learn --sweep DIR`: every job (or --shard's share) learned and flown; a single run writes
// DIR/jobs.tsv and prints the summary, a shard writes DIR/jobs-K-of-N.tsv.
void run_sweep(const LearnArgs& base, const SweepArgs& s) {
  std::vector<eval::SweepAxis> axes;
  for (const auto& v : s.vary) axes.push_back(eval::parse_axis(v));
  const std::string eval_tracks = s.eval_tracks.empty() ? base.tracks : s.eval_tracks;
  uint64_t h = hash_tracks(base.tracks, eval::fnv1a("eval tracks"));
  h = hash_tracks(eval_tracks, h);
  const eval::Sweep sweep(axes, s.seeds, describe(base) + "eval_tracks " + eval_tracks + "\n", h);
  // Every setting is checked before anything is learned.
  for (const auto& j : sweep.jobs()) {
    LearnArgs probe = base;
    for (const auto& [k, v] : j.settings) apply_setting(probe, k, v);
  }
  const std::optional<eval::Shard> shard =
      s.shard.empty() ? std::nullopt : std::optional<eval::Shard>(eval::parse_shard(s.shard));
  if (s.plan) {
    std::printf("%s", sweep.plan(shard).c_str());
    return;
  }
  const fs::path dir = s.dir;
  if (s.resume && !shard) throw std::runtime_error("--resume belongs to --shard K/N");
  if (shard && s.resume) {
    const fs::path f = eval::shard_file_name(dir, eval::kSweepStem, *shard);
    if (eval::shard_done(f, eval::kSweepKind, sweep.fingerprint(), *shard)) {
      std::printf("shard %s: %s is whole for this sweep already: nothing to learn\n", shard->text().c_str(),
                  f.string().c_str());
      return;
    }
  }
  eval::JobFile file = sweep.job_file(shard);
  for (const auto& j : sweep.jobs()) {
    if (shard && !shard->owns(j.index)) continue;
    LearnArgs a = base;
    for (const auto& [k, v] : j.settings) apply_setting(a, k, v);
    a.o.seed = j.seed;
    const fs::path job_dir = dir / sweep.job_dir(j);
    a.out = (job_dir / "cfn.cfnm").string();
    a.calib_out = (job_dir / "cfn_calib.txt").string();
    a.eval_dir = (job_dir / "eval").string();
    a.o.checkpoint_dir.clear();
    a.o.checkpoint_every = 0;
    std::printf("sweep job %zu of %zu: %s, seed %llu -> %s\n", j.index, sweep.jobs().size(),
                sweep.config_label(j.config).c_str(), static_cast<unsigned long long>(j.seed), job_dir.string().c_str());
    std::fflush(stdout);
    // The evaluation flights are on --eval-tracks; learning on --tracks.
    LearnArgs flown = a;
    flown.eval_dir.clear();
    LearnOutcome out = learn_once(flown);
    eval::SweepResult r;
    r.index = j.index;
    r.config = sweep.config_label(j.config);
    r.seed = j.seed;
    r.model = fs::path(a.out).lexically_relative(dir).generic_string();
    r.d_pid1 = out.last.d_size[0];
    r.d_pid2 = out.last.d_size[1];
    r.flushes = out.last.flushes;
    r.adam_steps = out.last.adam_steps;
    r.loss = static_cast<double>(out.last.loss);
    const learn::NetworkWeights& w = out.weights;
    std::printf("%s\n", eval::result_header().c_str());
    for (const auto& track : world::resolve_track_files(eval_tracks)) {
      eval::RaceOptions ro;
      ro.track_file = track;
      ro.out_dir = a.eval_dir;
      ro.perception = a.waypoints == "perception";
      ro.seed = j.seed;
      ro.run_name = track.stem().string() + "-cfn-float";
      auto f = eval::fly_float_cfn(w, ro);
      f.pilot = "cfn (float)";
      std::printf("%s\n", eval::result_row(f).c_str());
      std::fflush(stdout);
      r.score += f.score();
      r.time_s += f.time_s;
      r.resets += f.resets;
      r.full_tracks += f.gates_passed == f.gates_total;
      ++r.tracks;
    }
    if (r.tracks) {
      r.score /= r.tracks;
      r.time_s /= r.tracks;
    }
    file.rows[j.index] = eval::format_sweep_result(r);
  }
  if (shard) {
    const fs::path f = eval::shard_file_name(dir, eval::kSweepStem, *shard);
    eval::write_job_file(file, f);
    std::printf("shard %s: wrote %s (%zu of %zu jobs)\n", shard->text().c_str(), f.string().c_str(), file.rows.size(),
                sweep.jobs().size());
    return;
  }
  eval::write_job_file(file, dir / (std::string(eval::kSweepStem) + ".tsv"));
  std::printf("\n%s", eval::sweep_summary(file).c_str());
}

struct SweepMergeArgs {
  std::string dir;
  std::string markdown;
  bool missing = false;
};

// `cfn learn merge DIR`: the sweep's shard files joined into DIR/jobs.tsv and the summary table.
void run_sweep_merge(const SweepMergeArgs& m) {
  const eval::ShardScan scan = eval::scan_shards(m.dir, eval::kSweepStem, eval::kSweepKind);
  if (m.missing) {
    std::printf("%s\n", eval::array_list(scan.missing_shards).c_str());
    return;
  }
  const eval::JobFile merged = eval::merge_shards(scan);
  eval::write_job_file(merged, fs::path(m.dir) / (std::string(eval::kSweepStem) + ".tsv"));
  const std::string md = eval::sweep_summary(merged);
  std::printf("%s", md.c_str());
  if (!m.markdown.empty()) {
    std::ofstream out(m.markdown);
    if (!out || !(out << md)) throw std::runtime_error(m.markdown + ": cannot write the summary");
  }
}

void register_learn_commands(CLI::App& app) {
  auto a = std::make_shared<LearnArgs>();
  auto s = std::make_shared<SweepArgs>();
  auto* c = app.add_subcommand("learn", "learn the CFN online by trajectory filtering (Algorithm 1)");
  add_learn_options(c, a.get());
  c->add_option("--sweep", s->dir, "a sweep: one learning run per --vary configuration and --seeds seed, in this folder");
  c->add_option("--vary", s->vary, "with --sweep: NAME=V1,V2,... (a learn option and its values; repeat for more axes)");
  c->add_option("--seeds", s->seeds, "with --sweep: the seeds, comma-separated")->delimiter(',');
  c->add_option("--eval-tracks", s->eval_tracks, "with --sweep: tracks each learned CFN flies (default: --tracks)");
  c->add_flag("--plan", s->plan, "with --sweep: print the job list (of --shard's share) and learn nothing");
  c->add_option("--shard", s->shard, "with --sweep: K/N, only jobs i with i mod N = K; writes DIR/jobs-K-of-N.tsv");
  c->add_flag("--resume", s->resume, "with --shard: do nothing when the shard's file is whole for this sweep already");
  auto m = std::make_shared<SweepMergeArgs>();
  auto* merge = c->add_subcommand("merge", "join a sweep's shard files into DIR/jobs.tsv and its summary table");
  merge->add_option("dir", m->dir, "the sweep's folder")->required();
  merge->add_option("--markdown", m->markdown, "also write the summary to this file");
  merge->add_flag("--missing", m->missing, "print only the shards to re-run (for sbatch --array), empty when none");
  merge->callback([m] { run_sweep_merge(*m); });
  c->callback([a, s, merge] {
    if (merge->parsed()) return;
    if (s->dir.empty()) {
      if (!s->vary.empty() || s->plan || !s->shard.empty() || !s->eval_tracks.empty() || s->resume) {
        throw std::runtime_error("--vary, --plan, --shard, --resume and --eval-tracks belong to a sweep: add --sweep DIR");
      }
      learn_once(*a);
      return;
    }
    if (!a->out.empty() || !a->eval_dir.empty() || !a->calib_out.empty() || !a->average_out.empty()) {
      throw std::runtime_error(
          "--sweep names its outputs itself (DIR/<configuration>/seed-<s>/): drop --out, --calib-out, --average-out, --eval");
    }
    run_sweep(*a, *s);
  });
}

const cfn::cli::Registrar registrar{&register_learn_commands};

}  // namespace
