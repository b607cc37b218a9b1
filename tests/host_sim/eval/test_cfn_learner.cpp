// The online learner end to end on a small loop, inside the CI budget: deterministic from the
// seed, the loss falls, and the learned CFN, quantized to int8, flies the firmware's Cfn slot
// through the firmware kernels and passes gates.
#include "firmware/node/network_pilots.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/cfn_learner.hpp"
#include "tools/export/exporter.hpp"
#include "tools/export/firmware_view.hpp"
#include "tools/export/quantizer.hpp"

#include "tests/host_sim/world/test_tracks.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using namespace cfn;

namespace {

fs::path small_loop() {
  return world::testing::write_small_loop_track(fs::temp_directory_path() / "cfn-learner-test");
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

// A run-time int8 CfnModel over the quantizer's arrays (the same constants the exporter
// writes into firmware/weights).
struct RuntimeCfn {
  explicit RuntimeCfn(exporter::QuantizedNetwork q)
      : net(std::move(q)), model(exporter::firmware_view<spec::cfn_net::kLayers.size()>(net, inputs)) {}
  exporter::QuantizedNetwork net;
  std::vector<nn::InputQuantization> inputs;
  nn::CfnModel model{};
};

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
  o.out_dir = fs::temp_directory_path() / "cfn-learner-test" / "race";
  const eval::RaceResult r = eval::run_race(o, link);
  EXPECT_EQ(state.errors, 0u) << "every int8 inference ran";
  EXPECT_GE(r.gates_passed, 1) << eval::result_row(r);
}
