// The hand-off to the int8 side: the exporter's own plain-loop float forward pass over
// NetworkWeights (tools/export, written independently) must agree with Model::forward. If the
// two disagreed about OHWI, HWC or the dense-after-conv flattening, these would differ.
#include <gtest/gtest.h>

#include <cmath>

#include "host_sim/learn/model.hpp"
#include "tools/export/float_forward.hpp"

namespace cfn::learn {
namespace {

std::vector<float> random_input(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> v(static_cast<std::size_t>(n));
  for (float& x : v) x = static_cast<float>(rng.uniform());
  return v;
}

template <typename M>
void expect_same_outputs(M& model, const NetworkWeights& weights, uint64_t seed) {
  const std::vector<float> input = random_input(model.input_size(), seed);
  Eigen::MatrixXf row(1, model.input_size());
  for (int i = 0; i < model.input_size(); ++i) row(0, i) = input[static_cast<std::size_t>(i)];
  const Eigen::MatrixXf ours = model.forward(row, false);
  const std::vector<float> theirs = exporter::forward(weights, input);
  ASSERT_EQ(theirs.size(), static_cast<std::size_t>(ours.cols()));
  for (std::size_t j = 0; j < theirs.size(); ++j) {
    const float o = ours(0, static_cast<Eigen::Index>(j));
    EXPECT_NEAR(o, theirs[j], 1e-4f * (1.0f + std::abs(theirs[j]))) << "output " << j;
  }
}

TEST(LearnHandoff, PerceptionForwardEqualsTheExportersFloatForward) {
  Model m = make_model(spec::perception::kLayers, 17, "perception");
  const NetworkWeights w = m.weights();
  exporter::check_against_spec(w, spec::perception::kLayers);
  expect_same_outputs(m, w, 18);
}

TEST(LearnHandoff, CfnForwardEqualsTheExportersFloatForward) {
  Model m = make_model(spec::cfn_net::kLayers, 19, "cfn");
  const NetworkWeights w = m.weights();
  exporter::check_against_spec(w, spec::cfn_net::kLayers);
  expect_same_outputs(m, w, 20);
}

}  // namespace
}  // namespace cfn::learn
