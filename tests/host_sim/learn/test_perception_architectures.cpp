// The trainer's other perception architectures (host_sim/learn/perception_architectures.hpp):
// the spec's is the firmware's, another stays within the same budget, trains, and its files are
// told apart from the firmware's network by name.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include "host_sim/learn/model_file.hpp"
#include "host_sim/learn/perception_architectures.hpp"
#include "host_sim/learn/perception_network.hpp"
#include "tests/support/scratch.hpp"

namespace cfn::learn {
namespace {

namespace fs = std::filesystem;

TEST(PerceptionArchitectures, SpecIsTheFirmwaresNetworkUnderItsName) {
  const PerceptionArchitecture a = perception_architecture("spec");
  EXPECT_EQ(a.network_name, "perception");
  EXPECT_TRUE(a.in_firmware);
  ASSERT_EQ(a.layers.size(), spec::perception::kLayers.size());
  for (std::size_t i = 0; i < a.layers.size(); ++i) EXPECT_TRUE(same_shape(a.layers[i], spec::perception::kLayers[i]));
}

TEST(PerceptionArchitectures, WideTrunkKeepsTheSpecsInputsOutputsAndBudgetWithTwiceTheTrunkFeatures) {
  const PerceptionArchitecture a = perception_architecture("wide-trunk");
  EXPECT_FALSE(a.in_firmware);
  EXPECT_NE(a.network_name, "perception");
  EXPECT_EQ(a.layers.front().in_size(), spec::perception::kLayers.front().in_size());
  EXPECT_EQ(a.layers.back().out_size(), spec::kWaypointValues);
  EXPECT_EQ(wide_trunk::c5.out_size(), 2 * spec::perception::kTrunkOut);
  EXPECT_EQ(spec::budget::total_macs(wide_trunk::kLayers), int64_t{3173852});
  EXPECT_LT(spec::budget::total_macs(wide_trunk::kLayers), spec::budget::total_macs(spec::perception::kLayers));
  // The spec's dropout places: after each hidden dense layer, nowhere else.
  for (std::size_t i = 0; i < a.layers.size(); ++i)
    EXPECT_EQ(a.layers[i].dropout_after, spec::perception::kLayers[i].dropout_after) << "layer " << i;
}

TEST(PerceptionArchitectures, AnUnknownNameIsRefusedByName) {
  try {
    perception_architecture("resnet");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'resnet'"), std::string::npos) << e.what();
  }
}

TEST(PerceptionArchitectures, AWideTrunkFileLoadsAsItselfAndIsRefusedAsTheFirmwaresNetwork) {
  const PerceptionArchitecture wide = perception_architecture("wide-trunk");
  const PerceptionArchitecture spec_arch = perception_architecture("spec");
  const fs::path file = cfn::test_support::scratch_path("wide_trunk_test.cfnm");
  const Model saved(wide.network_name, wide.layers, 7);
  save_model(saved, file);
  Model loaded = load_model(file, wide.layers, wide.network_name);
  Model original = saved;
  Eigen::MatrixXf frame(1, wide.layers.front().in_size());  // one sample per row
  for (Eigen::Index j = 0; j < frame.cols(); ++j) frame(0, j) = static_cast<float>(j % 17) / 17.0f;
  EXPECT_EQ(loaded.forward(frame, false), original.forward(frame, false));
  try {
    load_model(file, spec_arch.layers, spec_arch.network_name);
    fs::remove(file);
    FAIL() << "a wide-trunk file loaded as the firmware's network";
  } catch (const ModelFileError& e) {
    EXPECT_EQ(e.problem(), ModelFileProblem::NameMismatch) << e.what();
  }
  fs::remove(file);
}

TEST(PerceptionArchitectures, AttitudeJoinsThreeAttitudeInputsToTheSpecsTrunkBeforeTheSpecsHead) {
  const PerceptionArchitecture a = perception_architecture("attitude");
  EXPECT_FALSE(a.in_firmware);
  EXPECT_EQ(a.network_name, "perception-attitude");
  EXPECT_EQ(a.trunk_layers, std::size_t{5});
  EXPECT_EQ(a.side_inputs, 3);
  EXPECT_EQ(a.input_size(), spec::perception::kLayers.front().in_size() + 3);
  ASSERT_EQ(a.layers.size(), spec::perception::kLayers.size());
  for (std::size_t i = 0; i < a.layers.size(); ++i) {
    EXPECT_EQ(a.layers[i].out_size(), spec::perception::kLayers[i].out_size()) << "layer " << i;
    EXPECT_EQ(a.layers[i].dropout_after, spec::perception::kLayers[i].dropout_after) << "layer " << i;
  }
  EXPECT_EQ(a.layers[5].in_size(), spec::perception::kTrunkOut + 3);  // the join
  // The spec's MACs and 3 x 1800 more for the attitude's weights in the first dense layer.
  EXPECT_EQ(spec::budget::total_macs(attitude_input::kTrunk) + spec::budget::total_macs(attitude_input::kHead),
            spec::budget::total_macs(spec::perception::kLayers) + 3 * 1800);
}

TEST(PerceptionArchitectures, TheAttitudeBytesAreTheUpDirectionInTheBodyFrameAndIgnoreTheHeading) {
  using A = std::array<uint8_t, kAttitudeInputs>;
  EXPECT_EQ(attitude_bytes(Eigen::Quaterniond::Identity()), (A{128, 128, 255}));  // level: up is body z
  // 30 degrees nose down (FLU: a positive turn about body y): up leans to the rear, x = -sin 30.
  const Eigen::Quaterniond nose_down(Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()));
  EXPECT_EQ(attitude_bytes(nose_down), (A{64, 128, 238}));  // (1 - 0.5) * 127.5, (1 + cos 30) * 127.5
  // Rolled 90 degrees right (a positive turn about body x lifts the left side): up is body +y.
  const Eigen::Quaterniond rolled(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
  EXPECT_EQ(attitude_bytes(rolled), (A{128, 255, 128}));
  // A turn about the world's vertical, as a perturbed view's yaw offset, changes nothing.
  const Eigen::Quaterniond yawed = Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitZ()) * nose_down;
  EXPECT_EQ(attitude_bytes(yawed), attitude_bytes(nose_down));
}

TEST(PerceptionArchitectures, AnAttitudeNetworkReadsItsAttitudeAndItsFileLoadsOnlyAsItself) {
  const PerceptionArchitecture att = perception_architecture("attitude");
  const fs::path file = cfn::test_support::scratch_path("attitude_arch_test.cfnm");
  PerceptionNetwork saved = PerceptionNetwork::make(att, 5);
  saved.save(file);
  PerceptionNetwork loaded = PerceptionNetwork::load(file, att);
  Eigen::MatrixXf x(2, att.input_size());  // one frame, twice, with two attitudes
  for (Eigen::Index j = 0; j < x.cols(); ++j) x(0, j) = x(1, j) = static_cast<float>(j % 17) / 17.0f;
  x(1, x.cols() - 3) = 0.25f;  // the second sample's up leans to the rear
  const Eigen::MatrixXf y = loaded.forward(x, false);
  EXPECT_EQ(y, saved.forward(x, false));  // the file round-trips
  EXPECT_GT((y.row(0) - y.row(1)).cwiseAbs().maxCoeff(), 1e-4f) << "the attitude changes nothing";
  // The firmware's network, wide-trunk, and a Model of the same layers refuse the file.
  for (const char* other : {"spec", "wide-trunk"}) {
    try {
      PerceptionNetwork::load(file, perception_architecture(other));
      ADD_FAILURE() << "an attitude file loaded as " << other;
    } catch (const ModelFileError& e) {
      SUCCEED() << e.what();
    }
  }
  EXPECT_THROW(load_model(file, att.layers, "perception"), ModelFileError);
  fs::remove(file);
}

}  // namespace
}  // namespace cfn::learn
