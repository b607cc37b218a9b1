// Run-time weights files: the compiled-in networks written as a weights file and read back
// into static storage answer exactly like the compiled-in arrays (raw int8 and Q16.16), and
// broken or wrong files are refused with an error naming the file and the problem.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "firmware/core/nn/model_blob.hpp"
#include "firmware/platform/posix/weights_file.hpp"
#include "firmware/weights/cfn_weights.h"
#include "firmware/weights/perception_weights.h"
#include "tests/support/scratch.hpp"

namespace {

namespace fs = std::filesystem;
using namespace cfn;

template <std::size_t N>
std::vector<uint8_t> blob(const std::array<spec::Layer, N>& layers, const nn::QuantizedModel<N>& m) {
  std::vector<uint8_t> out(nn::blob_bytes(layers));
  nn::BlobStatus st = nn::BlobStatus::BufferTooSmall;
  EXPECT_EQ(nn::write_model_blob(layers, m, out.data(), out.size(), &st), out.size());
  EXPECT_EQ(st, nn::BlobStatus::Ok);
  return out;
}

class WeightsFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = cfn::test_support::fresh_scratch_dir("weights_file_test");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string put(const std::string& name, const std::vector<uint8_t>& bytes) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                             static_cast<std::streamsize>(bytes.size()));
    return p.string();
  }
  fs::path dir_;
};

nn::PerceptionStorage g_perception;  // static storage, as in fc_sil
nn::CfnStorage g_cfn;

TEST_F(WeightsFile, RunTimePerceptionAndCfnAnswerExactlyAsTheCompiledInWeights) {
  const std::string pf = put("p.qmodel", blob(spec::perception::kLayers, weights::perception::kModel));
  const std::string cf = put("c.qmodel", blob(spec::cfn_net::kLayers, weights::cfn_net::kModel));
  const nn::PerceptionModel& pm = sil::load_weights_file(pf, g_perception);
  const nn::CfnModel& cm = sil::load_weights_file(cf, g_cfn);
  EXPECT_EQ(pm.model_hash, weights::perception::kModel.model_hash);
  EXPECT_NE(pm.layers[0].weights, weights::perception::kModel.layers[0].weights) << "a view of the file's copy";

  auto compiled = std::make_unique<nn::Perception>(weights::perception::kModel);
  auto runtime = std::make_unique<nn::Perception>(pm);
  uint64_t state = 12345;
  int differing = 0;
  for (int f = 0; f < 6; ++f) {
    uint8_t frame[nn::kFrameBytes];
    for (uint8_t& p : frame) p = static_cast<uint8_t>((state = state * 6364136223846793005ULL + 1) >> 56);
    int32_t a[spec::kWaypointValues], b[spec::kWaypointValues];
    ASSERT_EQ(compiled->infer(frame, a), nn::Status::Ok);
    ASSERT_EQ(runtime->infer(frame, b), nn::Status::Ok);
    for (int j = 0; j < spec::kWaypointValues; ++j) differing += a[j] != b[j];
    differing += compiled->raw_output() != runtime->raw_output();
  }
  EXPECT_EQ(differing, 0);

  nn::CfnNet c1(weights::cfn_net::kModel), c2(cm);
  for (int k = 0; k < 20; ++k) {
    int32_t in[spec::cfn_net::kInputs];
    for (int j = 0; j < spec::cfn_net::kInputs; ++j) in[j] = (k * 7919 + j * 104729) % 400000 - 200000;
    int32_t a[spec::kStickValues], b[spec::kStickValues];
    ASSERT_EQ(c1.infer(in, a), nn::Status::Ok);
    ASSERT_EQ(c2.infer(in, b), nn::Status::Ok);
    for (int j = 0; j < spec::kStickValues; ++j) EXPECT_EQ(a[j], b[j]) << "input " << k;
  }
}

TEST_F(WeightsFile, BrokenOrWrongFilesAreRefusedNamingFileAndProblem) {
  const std::vector<uint8_t> good = blob(spec::cfn_net::kLayers, weights::cfn_net::kModel);
  auto error = [&](const std::vector<uint8_t>& bytes) {
    const std::string f = put("bad.qmodel", bytes);
    try {
      sil::load_weights_file(f, g_cfn);
    } catch (const sil::WeightsFileError& e) {
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted";
    return std::string();
  };
  std::vector<uint8_t> b = good;
  b[0] = 'X';
  EXPECT_NE(error(b).find("bad magic"), std::string::npos);
  b = good;
  b[8] = 9;
  EXPECT_NE(error(b).find("version"), std::string::npos);
  b = good;
  b[24] ^= 1;  // first shape field
  EXPECT_NE(error(b).find("shape"), std::string::npos);
  b = good;
  b[b.size() - 200] ^= 0x10;  // inside the last layer's arrays
  const std::string e = error(b);
  EXPECT_TRUE(e.find("hash") != std::string::npos || e.find("out of range") != std::string::npos) << e;
  EXPECT_NE(error(std::vector<uint8_t>(good.begin(), good.end() - 1)).find("bytes"), std::string::npos);
  const std::string p = put("p.qmodel", blob(spec::perception::kLayers, weights::perception::kModel));
  try {
    sil::load_weights_file(p, g_cfn);
    ADD_FAILURE() << "a perception file accepted as the CFN";
  } catch (const sil::WeightsFileError& err) {
    EXPECT_NE(std::string(err.what()).find("cfn weights file"), std::string::npos) << err.what();
  }
  EXPECT_THROW(sil::load_weights_file((dir_ / "missing").string(), g_cfn), sil::WeightsFileError);
  // The hash check on its own: a weight byte changed with the file otherwise intact.
  nn::CfnStorage s;
  b = good;
  const std::size_t first_weight = 8 + 12 + 4 * 9 * spec::cfn_net::kLayers.size() + 8;
  b[first_weight] ^= 0x01;
  EXPECT_EQ(nn::read_model_blob(spec::cfn_net::kLayers, b.data(), b.size(), s), nn::BlobStatus::HashMismatch);
  EXPECT_EQ(nn::read_model_blob(spec::cfn_net::kLayers, good.data(), good.size(), s), nn::BlobStatus::Ok);
}

}  // namespace
