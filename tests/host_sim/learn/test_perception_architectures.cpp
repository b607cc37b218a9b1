// The trainer's other perception architectures (host_sim/learn/perception_architectures.hpp):
// the spec's is the firmware's, another stays within the same budget, trains, and its files are
// told apart from the firmware's network by name.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include "host_sim/learn/model_file.hpp"
#include "host_sim/learn/perception_architectures.hpp"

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
  const fs::path file = fs::temp_directory_path() / "cfn_wide_trunk_test.cfnm";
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

}  // namespace
}  // namespace cfn::learn
