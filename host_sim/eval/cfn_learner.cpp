#include "host_sim/eval/cfn_learner.hpp"

#include "firmware/core/pilot/pilot_table.hpp"
#include "firmware/node/network_pilots.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/progress.hpp"
#include "host_sim/learn/loss.hpp"
#include "host_sim/learn/model_file.hpp"
#include "host_sim/world/track.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace cfn::eval {
namespace {

// The compiled-in networks with this perception waypoint filter.
node::Networks with_filter(const pilot::WaypointFilterConfig& filter) {
  node::Networks n;
  n.perception_filter = filter;
  return n;
}

constexpr int kInputs = spec::cfn_net::kInputs;

// The host end of the firmware's Cfn slot (see the header: who flies, who labels).
struct LearnerSlot {
  enum class Flying { Teacher, CfnWithNoise, Cfn };
  Flying flying = Flying::Teacher;
  int teacher = 0;                        // 0: PID1, 1: PID2
  pilot::PilotBank bank;                  // the core's own gains
  learn::Model* model = nullptr;
  const InputNormalizer* norm = nullptr;  // null: the model reads raw inputs
  std::array<double, 4> noise{};
  // The latest call: the state s as the firmware built it, and both teachers' sticks on it.
  std::array<float, kInputs> state{};
  std::array<std::array<float, 4>, 2> labels{};
};

std::array<float, 4> values_of(const ctl::Sticks& s) {
  return {s.throttle.raw() / 65536.0f, s.aileron.raw() / 65536.0f, s.elevator.raw() / 65536.0f,
          s.rudder.raw() / 65536.0f};
}

fx::Q16 q16_of(double v) {
  return fx::Q16::from_raw(static_cast<int32_t>(std::lround(std::clamp(v, -2.0, 2.0) * 65536.0)));
}

pilot::PilotStatus slot_step(void* network, const pilot::PilotInput& input, ctl::Sticks& sticks) {
  auto& slot = *static_cast<LearnerSlot*>(network);
  std::int32_t raw[kInputs];
  node::cfn_inputs(input, raw);
  for (int j = 0; j < kInputs; ++j) slot.state[static_cast<size_t>(j)] = static_cast<float>(raw[j]) / 65536.0f;
  std::array<ctl::Sticks, 2> teacher{};
  pilot::pilot_for(pilot::PilotId::Pid1)(slot.bank, input, teacher[0]);
  pilot::pilot_for(pilot::PilotId::Pid2)(slot.bank, input, teacher[1]);
  slot.labels = {values_of(teacher[0]), values_of(teacher[1])};
  if (slot.flying == LearnerSlot::Flying::Teacher) {
    sticks = teacher[static_cast<size_t>(slot.teacher)];
    return pilot::PilotStatus::Ok;
  }
  Eigen::MatrixXf x(1, kInputs);
  for (int j = 0; j < kInputs; ++j) x(0, j) = slot.state[static_cast<size_t>(j)];
  if (slot.norm) x = slot.norm->apply(x);
  const Eigen::MatrixXf y = slot.model->forward(x, false);
  const bool noisy = slot.flying == LearnerSlot::Flying::CfnWithNoise;
  std::array<fx::Q16, 4> q{};
  for (int c = 0; c < 4; ++c) q[static_cast<size_t>(c)] = q16_of(y(0, c) + (noisy ? slot.noise[static_cast<size_t>(c)] : 0.0));
  sticks = ctl::clamp_sticks(ctl::Sticks{q[0], q[1], q[2], q[3]});
  return pilot::PilotStatus::Ok;
}

std::vector<spec::Layer> cfn_layers() {
  return std::vector<spec::Layer>(spec::cfn_net::kLayers.begin(), spec::cfn_net::kLayers.end());
}

}  // namespace

void InputNormalizer::add(const std::array<float, kInputs>& s) {
  if (frozen) return;
  ++count;
  for (size_t j = 0; j < s.size(); ++j) {
    const double d = s[j] - mean[j];
    mean[j] += d / static_cast<double>(count);
    m2[j] += d * (s[j] - mean[j]);
  }
}

float InputNormalizer::std_of(std::size_t j) const {
  if (count < 2) return 1.0f;
  return static_cast<float>(std::max(std::sqrt(m2[j] / static_cast<double>(count - 1)), 1e-2));
}

Eigen::MatrixXf InputNormalizer::apply(const Eigen::MatrixXf& rows) const {
  Eigen::MatrixXf out(rows.rows(), rows.cols());
  for (Eigen::Index j = 0; j < rows.cols(); ++j) {
    const auto ju = static_cast<size_t>(j);
    out.col(j) = (rows.col(j).array() - static_cast<float>(mean[ju])) / std_of(ju);
  }
  return out;
}

learn::NetworkWeights fold_normalisation(const learn::NetworkWeights& w, const InputNormalizer& n) {
  learn::NetworkWeights out = w;
  out.name = "cfn";
  learn::LayerWeights& l = out.layers.front();
  for (int o = 0; o < l.out_c; ++o) {
    double shift = 0.0;
    for (int i = 0; i < l.in_c; ++i) {
      float& wi = l.weights[static_cast<size_t>(o * l.in_c + i)];
      wi /= n.std_of(static_cast<size_t>(i));
      shift += static_cast<double>(wi) * n.mean[static_cast<size_t>(i)];
    }
    l.bias[static_cast<size_t>(o)] -= static_cast<float>(shift);
  }
  return out;
}

struct CfnLearner::Impl : EpisodeObserver {
  CfnLearner& L;
  LearnerSlot slot;
  learn::OrnsteinUhlenbeck ou;
  std::array<learn::TemporaryBuffer, 2> buffers;
  learn::OutcomeBuffer own;  // CFN-flown episodes' ticks, both labels (PID1 safe, PID2 fast)
  std::size_t exit_labelled = 0;
  Eigen::VectorXf loss_weights;
  int active = 0;  // the controller whose pairs are buffered this episode
  bool perception;
  std::size_t flushes = 0, flushed_pairs = 0;
  double loss_sum = 0.0;
  long loss_count = 0;
  std::size_t ticks = 0;

  explicit Impl(CfnLearner& learner)
      : L(learner),
        ou(learner.opt_.ou_theta_per_s, learner.opt_.ou_sigma, 1.0 / static_cast<double>(kCameraHz),
           learner.opt_.seed ^ 0x0E5CA1A7E0000001ULL),
        buffers{learn::TemporaryBuffer(learner.opt_.no_buffer ? 0 : learner.opt_.k[0]),
                learn::TemporaryBuffer(learner.opt_.no_buffer ? 0 : learner.opt_.k[1])},
        own(learner.opt_.no_buffer ? 0 : learner.opt_.k_cfn),
        loss_weights(4),
        perception(learner.opt_.waypoints == WaypointInput::Perception) {
    for (int c = 0; c < 4; ++c) loss_weights(c) = L.opt_.loss_weights[static_cast<size_t>(c)];
    slot.model = &L.model_;
    slot.norm = &L.norm_;
  }

  // The input statistics follow D (the pairs from index `before` on are new) until they freeze.
  void follow_d(std::size_t before) {
    for (std::size_t i = before; i < L.d_.size(); ++i) L.norm_.add(L.d_.pairs()[i].state);
    if (L.d_.size() >= L.opt_.norm_freeze) L.norm_.frozen = true;
  }
  void promote(learn::TemporaryBuffer& b) {
    const std::size_t before = L.d_.size();
    b.promote(L.d_);
    follow_d(before);
  }

  void adam_step() {
    if (L.d_.size() < static_cast<std::size_t>(L.opt_.batch)) return;
    Eigen::MatrixXf x, y, grad;
    if (L.opt_.balance_teachers)
      L.d_.sample_balanced(static_cast<std::size_t>(L.opt_.batch), L.batch_rng_, x, y);
    else
      L.d_.sample(static_cast<std::size_t>(L.opt_.batch), L.batch_rng_, x, y);
    L.model_.zero_grad();
    Eigen::MatrixXf input = L.norm_.apply(x);
    if (L.opt_.input_noise > 0.0)
      for (Eigen::Index i = 0; i < input.size(); ++i)
        input.data()[i] += static_cast<float>(L.opt_.input_noise * L.input_noise_rng_.normal());
    const Eigen::MatrixXf pred = L.model_.forward(input, true);
    const float loss = learn::weighted_l1_loss(pred, y, loss_weights, &grad);
    L.model_.backward(grad, false);
    L.adam_.step(L.model_);
    if (L.average_) L.average_->update(L.model_);
    loss_sum += loss;
    ++loss_count;
  }

  void on_exchange(const Episode& ep, const bridge::FcRequest& req, const bridge::FcResponse&) override {
    const bool tick = perception ? req.camera_frame != nullptr : req.waypoints_body.has_value();
    if (!tick) return;
    ++ticks;
    if (slot.flying == LearnerSlot::Flying::CfnWithNoise) slot.noise = ou.step();
    if (slot.flying == LearnerSlot::Flying::Cfn) {  // labelled by what follows (see the header)
      own.push(slot.state, slot.labels[0], slot.labels[1]);
      if (ep.on_track()) {
        const std::size_t before = L.d_.size();
        own.on_track(L.d_);
        follow_d(before);
      }
    } else {
      learn::StatePair p;
      p.state = slot.state;
      p.sticks = slot.labels[static_cast<size_t>(active)];
      p.controller = active;
      buffers[static_cast<size_t>(active)].push(p);
      if (ep.on_track()) promote(buffers[static_cast<size_t>(active)]);
    }
    adam_step();
  }

  EpisodeReport run_episode(int n, const world::Track& track, Progress& progress) {
    const LearnOptions& o = L.opt_;
    const int tracks = static_cast<int>(o.tracks.size());
    EpisodeReport rep;
    rep.episode = n;
    rep.track = track.name;
    if (n < o.explore_episodes) {
      slot.flying = LearnerSlot::Flying::CfnWithNoise;
      active = 0;
      ou.reset();
      slot.noise = {};
      rep.controller = "explore";
    } else if (n >= o.episodes - o.cfn_episodes) {
      slot.flying = LearnerSlot::Flying::Cfn;
      active = learn::OutcomeBuffer::kFast;
      rep.controller = "cfn";
    } else {
      slot.flying = LearnerSlot::Flying::Teacher;
      active = ((n - o.explore_episodes) / tracks) % 2;
      slot.teacher = active;
      rep.controller = active == 0 ? "pid1" : "pid2";
    }
    const bool cfn_flies = slot.flying == LearnerSlot::Flying::Cfn;

    fc::Config config;
    config.pilots.pid1 = o.pid1_gains;
    config.pilots.pid2 = o.pid2_gains;
    slot.bank = config.pilots;
    config.pilots.cfn = pilot::NetworkLink{&slot_step, &slot};
    bridge::InProcessLink link(config, with_filter(o.perception_filter));  // a fresh firmware per episode
    Episode ep(link);
    RaceOptions ro;
    ro.pilot = "cfn";
    ro.perception = perception;
    ro.physics = o.physics;
    ro.seed = o.seed + static_cast<uint64_t>(n);
    ep.reset(track, ro);
    ep.add_observer(*this);

    loss_sum = 0.0;
    loss_count = 0;
    ticks = 0;
    const double limit_s = n < o.explore_episodes ? std::min(o.explore_time_s, o.episode_time_limit_s)
                                                  : o.episode_time_limit_s;
    const auto limit_us = static_cast<uint64_t>(limit_s * 1e6);
    learn::TemporaryBuffer& b = buffers[static_cast<size_t>(active)];
    std::size_t flushes_before = flushes;
    while (!ep.finished() && ep.time_us() < limit_us) {
      const LeaveReason left = ep.step().left_track;
      if (left != LeaveReason::None) {
        // Off the track: a teacher's buffer is flushed, none of it enters D (a CFN-flown one
        // enters with PID1's labels); the vehicle is put back.
        ++flushes;
        if (cfn_flies) {  // the stretch that led off the track enters D with PID1's labels
          const std::size_t before = L.d_.size();
          exit_labelled += own.left_track(L.d_, L.opt_.exit_copies);
          follow_d(before);
        } else {
          flushed_pairs += b.flush();
        }
        ++rep.leaves[static_cast<size_t>(left)];
        ep.put_back_on_track();
      }
      if (o.show_progress && progress.enabled() && ep.time_us() % 100000 == 0) {
        const auto sc = ep.referee().score();
        char line[200];
        std::snprintf(line, sizeof line,
                      "episode %d/%d  %s  %s  gates %3.0f%%  |D| pid1 %zu pid2 %zu  flushes %zu  loss %.4f",
                      n + 1, o.episodes, track.name.c_str(), rep.controller.c_str(), 100.0 * sc.fraction(),
                      L.d_.size_of(0), L.d_.size_of(1), flushes,
                      loss_count ? loss_sum / static_cast<double>(loss_count) : 0.0);
        progress.update(line);
      }
    }
    if (ep.finished()) {  // the finish: every buffered pair led to it
      const std::size_t before = L.d_.size();
      own.promote_all(L.d_);
      b.promote_all(L.d_);
      follow_d(before);
    } else {  // time limit: fate unknown, dropped (not counted as a flush)
      b.flush();
      own.drop();
    }
    rep.episode_flushes = flushes - flushes_before;
    rep.finished = ep.finished();
    rep.gates_fraction = ep.referee().score().fraction();
    rep.time_s = ep.time_us() * 1e-6;
    rep.ticks = ticks;
    rep.d_size = {L.d_.size_of(0), L.d_.size_of(1)};
    rep.flushes = flushes;
    rep.flushed_pairs = flushed_pairs;
    rep.exit_labelled = exit_labelled;
    rep.loss = loss_count ? static_cast<float>(loss_sum / static_cast<double>(loss_count)) : 0.0f;
    rep.adam_steps = L.adam_.steps();
    return rep;
  }
};

CfnLearner::CfnLearner(LearnOptions options)
    : opt_(std::move(options)),
      model_(learn::make_model(spec::cfn_net::kLayers, opt_.seed, "cfn")),
      adam_(opt_.lr),
      batch_rng_(opt_.seed ^ 0xBA7C4E5000000001ULL),
      input_noise_rng_(opt_.seed ^ 0x1A9E7705E0000001ULL) {
  if (!(opt_.input_noise >= 0.0)) throw std::invalid_argument("cfn learn: --input-noise must be >= 0");
  if (opt_.tracks.empty()) throw std::invalid_argument("cfn learn: no training tracks");
  if (opt_.batch < 1) throw std::invalid_argument("cfn learn: --batch must be >= 1");
  if (opt_.episodes < 1) throw std::invalid_argument("cfn learn: --episodes must be >= 1");
  if (opt_.cfn_episodes < 0 || opt_.cfn_episodes > opt_.episodes - opt_.explore_episodes)
    throw std::invalid_argument("cfn learn: --cfn-episodes must be in [0, episodes - explore episodes]");
  model_.set_dropout_rate(opt_.dropout);
  model_.set_dropout_seed(opt_.seed ^ 0xD80F0E7000000001ULL);
  if (opt_.average_decay != 0.0) average_.emplace(opt_.average_decay);  // checks the decay
}

CfnLearner::~CfnLearner() = default;

void CfnLearner::run(const std::function<void(const EpisodeReport&)>& on_episode) {
  std::vector<world::Track> tracks;
  for (const auto& f : opt_.tracks) tracks.push_back(world::load_track(f));
  Impl impl(*this);
  Progress progress("learn");  // drawn on a terminal only, and only with show_progress
  for (int n = 0; n < opt_.episodes; ++n) {
    const size_t t = static_cast<size_t>(n) % tracks.size();
    const EpisodeReport rep = impl.run_episode(n, tracks[t], progress);
    reports_.push_back(rep);
    if (on_episode) on_episode(rep);
    if (!opt_.checkpoint_dir.empty() && opt_.checkpoint_every > 0 && (n + 1) % opt_.checkpoint_every == 0) {
      std::filesystem::create_directories(opt_.checkpoint_dir);
      learn::write_model_file(weights(), cfn_layers(),
                              opt_.checkpoint_dir / ("cfn-episode-" + std::to_string(n + 1) + ".cfnm"));
    }
  }
  progress.finish();
}

learn::NetworkWeights CfnLearner::weights() const { return fold_normalisation(model_.weights(), norm_); }

learn::NetworkWeights CfnLearner::averaged_weights() const {
  if (!average_) throw std::logic_error("cfn learn: no weight average is kept (average_decay 0)");
  return fold_normalisation(average_->weights(), norm_);
}

RaceResult fly_float_cfn(const learn::NetworkWeights& weights, RaceOptions options,
                         const pilot::WaypointFilterConfig& perception_filter) {
  learn::Model model = learn::Model::from_weights(weights, cfn_layers());
  LearnerSlot slot;
  slot.flying = LearnerSlot::Flying::Cfn;
  slot.model = &model;
  fc::Config config;
  slot.bank = config.pilots;
  config.pilots.cfn = pilot::NetworkLink{&slot_step, &slot};
  bridge::InProcessLink link(config, with_filter(perception_filter));
  options.pilot = "cfn";
  return run_race(options, link);
}

}  // namespace cfn::eval
