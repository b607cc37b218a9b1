// The online learner end to end on a small loop, inside the CI budget: deterministic from the
// seed, the loss falls, and the learned CFN, quantized to int8, flies the firmware's Cfn slot
// through the firmware kernels and passes gates.
#include "firmware/core/math/quat.hpp"
#include "firmware/core/pilot/pilot_table.hpp"
#include "firmware/node/network_pilots.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/cfn_learner.hpp"
#include "host_sim/eval/job_file.hpp"
#include "tools/export/exporter.hpp"
#include "tools/export/firmware_view.hpp"
#include "tools/export/float_forward.hpp"
#include "tools/export/quantizer.hpp"

#include "tests/host_sim/world/test_tracks.hpp"
#include "tests/support/scratch.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <cmath>
#include <numeric>

namespace fs = std::filesystem;
using namespace cfn;

namespace {

fs::path small_loop() {
  return world::testing::write_small_loop_track(cfn::test_support::scratch_path("learner-test"));
}

eval::LearnOptions small_options(int episodes) {
  eval::LearnOptions o;
  o.tracks = {small_loop()};
  o.episodes = episodes;
  o.explore_episodes = 1;
  o.explore_time_s = 3.0;
  o.episode_time_limit_s = 40.0;
  o.waypoints = eval::WaypointInput::GroundTruth;
  o.dropout = 0.0;
  o.show_progress = false;
  return o;
}

// The pilots' input rebuilt from a pair's 20 state values. The pilots read the attitude only
// through world-frame z (roll and pitch), so yaw 0 serves, up to the Euler round trip's last bits.
pilot::PilotInput pilot_input_of(const learn::StatePair& p) {
  const auto q = [&](std::size_t j) { return fx::Q16::from_raw(static_cast<int32_t>(std::lround(p.state[j] * 65536.0f))); };
  pilot::PilotInput in{};
  for (std::size_t w = 0; w < pilot::kWaypointCount; ++w) in.waypoints_body_m[w] = {q(3 * w), q(3 * w + 1), q(3 * w + 2)};
  in.attitude = math::from_euler(math::Euler{q(15), q(16), fx::Q16{}});
  in.velocity_body_m_s = {q(17), q(18), q(19)};
  return in;
}

// A run-time int8 CfnModel over the quantizer's arrays (the same constants the exporter
// writes into firmware/weights).
struct RuntimeCfn {
  explicit RuntimeCfn(exporter::QuantizedNetwork q)
      : net(std::move(q)), model(exporter::firmware_view<spec::cfn_net::kLayers.size()>(net, inputs)) {}
  exporter::QuantizedNetwork net;
  std::vector<nn::InputQuantization> inputs;
  nn::CfnModel model{};
};

// The weights' bits (every layer's weights, then its bias), hashed.
uint64_t weights_hash(const learn::NetworkWeights& w) {
  uint64_t h = eval::fnv1a({});  // the offset basis
  for (const auto& layer : w.layers) {
    for (const auto* v : {&layer.weights, &layer.bias}) {
      h = eval::fnv1a(std::string_view(reinterpret_cast<const char*>(v->data()), v->size() * sizeof(float)), h);
    }
  }
  return h;
}

}  // namespace

TEST(CfnLearner, SameSeedGivesIdenticalWeights) {
  eval::CfnLearner a(small_options(2)), b(small_options(2));
  a.run();
  b.run();
  ASSERT_GT(a.database().size(), 100u);
  const auto wa = a.weights(), wb = b.weights();
  ASSERT_EQ(wa.layers.size(), wb.layers.size());
  for (std::size_t i = 0; i < wa.layers.size(); ++i) {
    EXPECT_EQ(wa.layers[i].weights, wb.layers[i].weights) << "layer " << i;
    EXPECT_EQ(wa.layers[i].bias, wb.layers[i].bias) << "layer " << i;
  }
}

// With Debian 12's compiler and libraries, the learner's arithmetic does not depend on the
// x86-64 CPU (docs/training.md, "A CPU-dependent instruction in Adam"): generic SSE2 code, no
// CPU-approximated instruction (Adam's root is std::sqrt, not Eigen's RSQRTPS-based one),
// Eigen's blocking pinned. So a short learning run gives these bits on any such machine, as
// make train's CFN gave the committed bytes on an Intel Xeon and on an AMD EPYC. A change to
// the learner that changes what it learns changes this hash: update it, and re-learn or
// re-state the committed models (their make train lines).
TEST(CfnLearner, ALearningRunGivesTheSameBitsOnEveryMachine) {
  eval::CfnLearner learner(small_options(2));
  learner.run();
  EXPECT_EQ(eval::hex16(weights_hash(learner.weights())), "4df47d35d77bf478");
}

// The moving average only reads the trained weights: the same seed learns the same weights with
// it as without, and the average is a different network that still flies.
TEST(CfnLearner, AWeightAverageLeavesTrainingUnchangedAndIsAnotherNetwork) {
  eval::LearnOptions with = small_options(2);
  with.average_decay = 0.99;
  eval::CfnLearner a(small_options(2)), b(with);
  a.run();
  b.run();
  const auto wa = a.weights(), wb = b.weights(), avg = b.averaged_weights();
  EXPECT_THROW(a.averaged_weights(), std::logic_error);
  ASSERT_EQ(avg.layers.size(), wb.layers.size());
  EXPECT_EQ(avg.name, "cfn");
  bool differs = false;
  for (std::size_t i = 0; i < wa.layers.size(); ++i) {
    EXPECT_EQ(wa.layers[i].weights, wb.layers[i].weights) << "layer " << i;
    EXPECT_EQ(wa.layers[i].bias, wb.layers[i].bias) << "layer " << i;
    differs = differs || avg.layers[i].weights != wb.layers[i].weights;
  }
  EXPECT_TRUE(differs) << "the average is the last step's weights";
  eval::RaceOptions o;
  o.track_file = small_loop();
  o.show_progress = false;
  o.out_dir = cfn::test_support::scratch_path("learner-test") / "average";
  const eval::RaceResult r = eval::fly_float_cfn(avg, o);
  EXPECT_GE(r.gates_passed, 1) << eval::result_row(r);
}

TEST(CfnLearner, LossFallsAndTheInt8CfnPassesGatesInTheFirmware) {
  eval::CfnLearner learner(small_options(12));
  learner.run();
  const auto& reps = learner.reports();
  ASSERT_EQ(reps.size(), 12u);
  EXPECT_LT(reps.back().loss, 0.5f * reps[1].loss) << "first teacher episode " << reps[1].loss;
  EXPECT_GT(reps.back().d_size[0], 1000u);

  std::vector<std::vector<float>> calib;
  const auto& pairs = learner.database().pairs();
  for (std::size_t i = 0; i < pairs.size(); ++i) {  // the whole range D saw: per-input scales clip outside it
    calib.emplace_back(pairs[i].state.begin(), pairs[i].state.end());
  }
  RuntimeCfn cfn(exporter::quantize_for_firmware(exporter::NetId::Cfn, learner.weights(), calib));
  node::CfnPilotState state(cfn.model);
  fc::Config config;
  config.pilots.cfn = node::cfn_pilot_link(state);
  bridge::InProcessLink link(config);
  eval::RaceOptions o;
  o.track_file = small_loop();
  o.pilot = "cfn";
  o.show_progress = false;
  o.out_dir = cfn::test_support::scratch_path("learner-test") / "race";
  const eval::RaceResult r = eval::run_race(o, link);
  EXPECT_EQ(state.errors, 0u) << "every int8 inference ran";
  EXPECT_GE(r.gates_passed, 1) << eval::result_row(r);
}

TEST(CfnLearner, ACfnFlownEpisodeLearnsPid2OnTrackAndPid1OnlyBeforeItsExits) {
  eval::LearnOptions o = small_options(4);
  o.cfn_episodes = 1;  // explore, PID1, PID2, then the CFN flies
  o.k_cfn = 30;
  o.exit_copies = 2;
  // A seed whose CFN leaves the track in its episode, which this test needs (seeds 2, 3, 4, 7
  // and 8 do under the rk3-2ms physics; seed 1, which did under rk2-1ms, flies it clean).
  o.seed = 2;
  eval::CfnLearner learner(o);
  learner.run();
  const auto& reps = learner.reports();
  ASSERT_EQ(reps.size(), 4u);
  EXPECT_EQ(reps[1].controller, "pid1");
  EXPECT_EQ(reps[2].controller, "pid2");
  const auto& own = reps[3];
  ASSERT_EQ(own.controller, "cfn");
  const auto& before = reps[2];
  const std::size_t exits = static_cast<std::size_t>(std::accumulate(own.leaves.begin(), own.leaves.end(), 0));
  EXPECT_EQ(own.d_size[0] - before.d_size[0], own.exit_labelled - before.exit_labelled)
      << "PID1's labels enter D only from the stretches that led off the track";
  EXPECT_EQ((own.exit_labelled - before.exit_labelled) % 2, 0u) << "each exit pair twice (exit_copies 2)";
  EXPECT_GT(exits, 0u) << "the small loop's CFN, learned from three short episodes, leaves the track";
  EXPECT_GE(own.exit_labelled - before.exit_labelled, 2 * exits) << "each exit labels at least its leaving tick";
  // Every other tick enters D with PID2's label, except the last k_cfn of a time-limited episode
  // and the ticks that led to each exit (at most k_cfn + 1 each).
  const std::size_t fast = own.d_size[1] - before.d_size[1];
  EXPECT_LE(fast + (own.exit_labelled - before.exit_labelled) / 2, own.ticks);
  EXPECT_GE(fast + (own.exit_labelled - before.exit_labelled) / 2 + o.k_cfn + 1, own.ticks);
  EXPECT_GT(fast, own.ticks / 2) << "the CFN flew on track most of its episode";

  // The labels themselves: each pair's sticks are its teacher's on its state (pilot_input_of).
  const auto teacher_sticks = [](const learn::StatePair& p, pilot::PilotId id) {
    const pilot::PilotInput in = pilot_input_of(p);
    ctl::Sticks s{};
    fc::Config config;
    pilot::pilot_for(id)(config.pilots, in, s);
    return std::array<float, 4>{s.throttle.raw() / 65536.0f, s.aileron.raw() / 65536.0f,
                                s.elevator.raw() / 65536.0f, s.rudder.raw() / 65536.0f};
  };
  const auto& pairs = learner.database().pairs();
  std::size_t checked = 0, teachers_differ = 0;
  for (std::size_t i = before.d_size[0] + before.d_size[1]; i < pairs.size(); ++i) {
    const auto& p = pairs[i];
    const auto pid1 = teacher_sticks(p, pilot::PilotId::Pid1), pid2 = teacher_sticks(p, pilot::PilotId::Pid2);
    const auto& want = p.controller == 1 ? pid2 : pid1;
    for (std::size_t c = 0; c < 4; ++c) {
      ASSERT_NEAR(p.sticks[c], want[c], 2e-3) << "pair " << i << " (controller " << p.controller << ") stick " << c;
    }
    teachers_differ += std::abs(pid1[2] - pid2[2]) > 0.05f;
    ++checked;
  }
  EXPECT_GT(checked, 100u);
  EXPECT_GT(teachers_differ, checked / 2) << "the teachers' elevators differ, so the check tells them apart";
}

// A retuned teacher (--pid2-gains) flies PID2's episode and labels its pairs: each PID2 pair's
// sticks are the retuned pilot's on the pair's state, not the firmware's PID2's.
TEST(CfnLearner, ARetunedPid2FliesAndLabelsItsEpisode) {
  eval::LearnOptions o = small_options(3);  // explore, PID1, PID2
  o.pid2_gains.cruise_speed_m_s = fx::Q16::from_int(7);
  o.pid2_gains.cruise_elevator = fx::Q16::from_milli(300);
  eval::CfnLearner learner(o);
  learner.run();
  ASSERT_EQ(learner.reports().back().controller, "pid2");
  std::size_t checked = 0, firmware_differs = 0;
  for (const auto& p : learner.database().pairs()) {
    if (p.controller != 1) continue;
    const pilot::PilotInput in = pilot_input_of(p);
    const ctl::Sticks retuned = pilot::fly_racing_pilot(o.pid2_gains, in);
    const ctl::Sticks firmware = pilot::fly_racing_pilot(pilot::default_pid2_gains(), in);
    ASSERT_NEAR(p.sticks[2], retuned.elevator.raw() / 65536.0f, 2e-3) << "PID2 pair " << checked;
    firmware_differs += std::abs(firmware.elevator.raw() - retuned.elevator.raw()) > 0.05 * 65536;
    ++checked;
  }
  EXPECT_GT(checked, 100u);
  EXPECT_GT(firmware_differs, checked / 2) << "the retuned and the firmware's PID2 differ, so the check tells them apart";
}

// --input-noise smooths what is learned: the mean change of the learned sticks when every input
// moves by a small step (its own spread over D times 0.05) is smaller with the noise than
// without, on the same run otherwise.
TEST(CfnLearner, InputNoiseMakesTheLearnedSticksLessSensitiveToSmallInputChanges) {
  auto sensitivity = [](double noise) {
    eval::LearnOptions o = small_options(3);
    o.input_noise = noise;
    eval::CfnLearner learner(o);
    learner.run();
    const auto net = learner.weights();
    const auto& pairs = learner.database().pairs();
    const std::size_t n_in = static_cast<std::size_t>(spec::cfn_net::kInputs);
    eval::InputNormalizer spread;
    for (const auto& p : pairs) spread.add(p.state);
    learn::Rng rng(7);
    double change = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < pairs.size(); i += 10) {
      std::vector<float> x(pairs[i].state.begin(), pairs[i].state.end()), moved = x;
      for (std::size_t j = 0; j < n_in; ++j) moved[j] += 0.05f * spread.std_of(j) * (rng.uniform() < 0.5 ? -1.0f : 1.0f);
      const auto a = exporter::forward(net, x), b = exporter::forward(net, moved);
      for (std::size_t k = 0; k < a.size(); ++k, ++count) change += std::fabs(a[k] - b[k]);
    }
    return change / static_cast<double>(count);
  };
  const double plain = sensitivity(0.0), noisy = sensitivity(0.3);
  EXPECT_LT(noisy, 0.8 * plain) << "mean stick change: without noise " << plain << ", with " << noisy;
}

TEST(CfnLearner, ANegativeInputNoiseIsRefused) {
  eval::LearnOptions o = small_options(1);
  o.input_noise = -0.1;
  EXPECT_THROW(eval::CfnLearner{o}, std::invalid_argument);
}
