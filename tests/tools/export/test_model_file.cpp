// `cfn export --model`: a trained model file written by host_sim/learn is read, checked
// against the spec, and quantizes exactly like the same weights in memory.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "firmware/weights/cfn_weights.h"
#include "host_sim/learn/model_file.hpp"
#include "tools/export/exporter.hpp"
#include "tests/support/scratch.hpp"

namespace {

using namespace cfn::exporter;
namespace fs = std::filesystem;

class ModelFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = cfn::test_support::fresh_scratch_dir("model_file_test");
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::vector<cfn::spec::Layer> cfn_layers() {
  return {cfn::spec::cfn_net::kLayers.begin(), cfn::spec::cfn_net::kLayers.end()};
}

TEST_F(ModelFile, ExportFromFileEqualsTheInMemoryWeights) {
  ASSERT_TRUE(model_files_supported());
  const fs::path file = dir_ / "cfn.cfnmodel";
  cfn::learn::write_model_file(random_model(NetId::Cfn, 1), cfn_layers(), file);
  const auto loaded = load_model_weights(NetId::Cfn, file.string());
  const auto q = quantize_for_firmware(NetId::Cfn, loaded, random_calibration(NetId::Cfn, 1, kDefaultCalibrationCount));
  const auto in_memory = quantize_for_firmware(NetId::Cfn, random_model(NetId::Cfn, 1),
                                               random_calibration(NetId::Cfn, 1, kDefaultCalibrationCount));
  EXPECT_EQ(model_hash(q), model_hash(in_memory));
}

TEST_F(ModelFile, PerceptionFileAsCfnAndCorruptFileAreErrorsNamingTheFile) {
  const fs::path file = dir_ / "small.cfnmodel";
  cfn::learn::write_model_file(random_model(NetId::Cfn, 2), cfn_layers(), file);
  try {
    load_model_weights(NetId::Perception, file.string());
    FAIL() << "a CFN file loaded as perception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("small.cfnmodel"), std::string::npos) << e.what();
  }
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(200);
  f.put('\x55');
  f.close();
  EXPECT_THROW(load_model_weights(NetId::Cfn, file.string()), std::runtime_error);
}

}  // namespace
