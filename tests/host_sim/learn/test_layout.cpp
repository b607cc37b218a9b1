// The float hand-off layout (network_weights.hpp): conv weights OHWI, dense [out][in],
// activations HWC, dense after conv reading the HWC tensor flattened; and the spec checks.
#include <gtest/gtest.h>

#include <set>

#include "host_sim/learn/dataset.hpp"
#include "host_sim/learn/model.hpp"

namespace cfn::learn {
namespace {

Eigen::MatrixXf random_mat(Eigen::Index r, Eigen::Index c, uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXf m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(2.0 * rng.uniform() - 1.0);
  return m;
}

constexpr int kH = 3, kW = 4, kC = 2, kOut = 2, kK = 3;

// Weight o,ky,kx,c in OHWI and input y,x,c in HWC, computed by hand-written loops.
float ohwi(int o, int ky, int kx, int c) { return 0.1f * o - 0.05f * ky + 0.02f * kx + 0.3f * c - 0.1f; }
float hwc(int y, int x, int c) { return static_cast<float>(y * 10 + x) * (c == 0 ? 1.0f : -0.5f); }

NetworkWeights tiny_conv_weights() {
  LayerWeights lw;
  lw.kind = LayerKind::Conv2d;
  lw.in_h = kH;
  lw.in_w = kW;
  lw.in_c = kC;
  lw.out_c = kOut;
  lw.kernel = kK;
  lw.stride = 2;
  lw.pad = 1;
  lw.relu = false;
  for (int o = 0; o < kOut; ++o)
    for (int ky = 0; ky < kK; ++ky)
      for (int kx = 0; kx < kK; ++kx)
        for (int c = 0; c < kC; ++c) lw.weights.push_back(ohwi(o, ky, kx, c));
  lw.bias = {0.25f, -1.0f};
  return {"tiny", {lw}};
}

TEST(LearnLayout, ConvForwardEqualsHandComputedOhwiOnHwcInput) {
  Model m = Model::from_weights(tiny_conv_weights());
  Eigen::MatrixXf x(1, kH * kW * kC);
  for (int y = 0; y < kH; ++y)
    for (int xx = 0; xx < kW; ++xx)
      for (int c = 0; c < kC; ++c) x(0, (y * kW + xx) * kC + c) = hwc(y, xx, c);
  const Eigen::MatrixXf out = m.forward(x, false);
  const int oh = 2, ow = 2;  // (3 + 2 - 3) / 2 + 1, (4 + 2 - 3) / 2 + 1
  ASSERT_EQ(out.cols(), oh * ow * kOut);
  const float bias[kOut] = {0.25f, -1.0f};
  for (int oy = 0; oy < oh; ++oy)
    for (int ox = 0; ox < ow; ++ox)
      for (int o = 0; o < kOut; ++o) {
        double expected = bias[o];
        for (int ky = 0; ky < kK; ++ky)
          for (int kx = 0; kx < kK; ++kx) {
            const int iy = oy * 2 - 1 + ky, ix = ox * 2 - 1 + kx;
            if (iy < 0 || iy >= kH || ix < 0 || ix >= kW) continue;
            for (int c = 0; c < kC; ++c) expected += double{ohwi(o, ky, kx, c)} * hwc(iy, ix, c);
          }
        EXPECT_NEAR(out(0, (oy * ow + ox) * kOut + o), expected, 1e-5) << "oy " << oy << " ox " << ox << " o " << o;
      }
}

TEST(LearnLayout, WeightsRoundTripKeepsOhwiOrder) {
  const NetworkWeights in = tiny_conv_weights();
  const NetworkWeights out = Model::from_weights(in).weights();
  ASSERT_EQ(out.layers.size(), 1u);
  EXPECT_EQ(out.layers[0].weights, in.layers[0].weights);
  EXPECT_EQ(out.layers[0].bias, in.layers[0].bias);
  EXPECT_EQ(out.name, "tiny");
  EXPECT_EQ(out.layers[0].kind, LayerKind::Conv2d);
  EXPECT_EQ(out.layers[0].pad, 1);
}

TEST(LearnLayout, DenseAfterConvReadsHwcFlattenedAndUsesOutInOrder) {
  NetworkWeights nw = tiny_conv_weights();
  LayerWeights d;
  d.kind = LayerKind::Dense;
  d.in_c = 2 * 2 * kOut;
  d.out_c = 2;
  for (int o = 0; o < d.out_c; ++o)
    for (int i = 0; i < d.in_c; ++i) d.weights.push_back(o == 0 ? static_cast<float>(i) : (i == 5 ? 1.0f : 0.0f));
  d.bias = {0.0f, 0.0f};
  nw.layers.push_back(d);
  Model full = Model::from_weights(nw);
  Model conv_only = Model::from_weights(tiny_conv_weights());
  const Eigen::MatrixXf x = random_mat(2, kH * kW * kC, 1);
  const Eigen::MatrixXf hidden = conv_only.forward(x, false);
  const Eigen::MatrixXf y = full.forward(x, false);
  for (int s = 0; s < 2; ++s) {
    double weighted = 0;
    for (int i = 0; i < d.in_c; ++i) weighted += i * double{hidden(s, i)};
    EXPECT_NEAR(y(s, 0), weighted, 1e-4);
    // Unit 1 picks HWC index 5 = (y 1, x 0, channel 1).
    EXPECT_FLOAT_EQ(y(s, 1), hidden(s, (1 * 2 + 0) * kOut + 1));
  }
}

TEST(LearnLayout, BatchedForwardEqualsOneSampleAtATime) {
  Model m = make_model(spec::perception::kLayers, 5, "perception");
  const Eigen::MatrixXf x = random_mat(3, m.input_size(), 2);
  const Eigen::MatrixXf batch = m.forward(x, false);
  for (int s = 0; s < 3; ++s) {
    const Eigen::MatrixXf one = m.forward(x.row(s), false);
    for (int j = 0; j < m.output_size(); ++j) EXPECT_NEAR(batch(s, j), one(0, j), 1e-5f);
  }
}

TEST(LearnLayout, SpecNetworksHaveTheSpecSizes) {
  Model p = make_model(spec::perception::kLayers, 1, "perception");
  EXPECT_EQ(p.input_size(), 64 * 48);
  EXPECT_EQ(p.output_size(), spec::kWaypointValues);
  const NetworkWeights w = p.weights();
  ASSERT_EQ(w.layers.size(), spec::perception::kLayers.size());
  for (std::size_t i = 0; i < w.layers.size(); ++i) {
    EXPECT_EQ(static_cast<int>(w.layers[i].weights.size()), spec::perception::kLayers[i].weight_count()) << i;
    EXPECT_EQ(static_cast<int>(w.layers[i].bias.size()), spec::perception::kLayers[i].out_c) << i;
  }
  Model c = make_model(spec::cfn_net::kLayers, 1, "cfn");
  EXPECT_EQ(c.input_size(), spec::kWaypointValues + spec::kStateValues);
  EXPECT_EQ(c.output_size(), spec::kStickValues);
  End2EndModel e = make_end2end(spec::end2end::kTrunk, spec::end2end::kHead, 1);
  EXPECT_EQ(e.state_size(), spec::kStateValues);
  EXPECT_EQ(e.input_size(), 64 * 48 + spec::kStateValues);
  EXPECT_EQ(e.weights().layers.size(), 9u);
  EXPECT_EQ(e.weights().name, "end2end");
}

TEST(LearnLayout, HeInitHasTheFanInVariance) {
  Model m = make_model(std::array<spec::Layer, 1>{spec::dense(200, 300, false)}, 3);
  const std::vector<float> w = m.weights().layers[0].weights;
  double sum = 0, sq = 0;
  for (float v : w) {
    sum += v;
    sq += double{v} * v;
  }
  const double mean = sum / w.size();
  EXPECT_NEAR(mean, 0.0, 0.005);
  EXPECT_NEAR(sq / w.size() - mean * mean, 2.0 / 200.0, 0.0005);
}

TEST(LearnLayout, LayersThatDoNotChainAreRejectedNamingTheLayer) {
  try {
    Model m("broken", {spec::dense(4, 5, true), spec::dense(6, 2, false)}, 1);
    FAIL() << "expected ShapeError";
  } catch (const ShapeError& e) {
    EXPECT_NE(std::string(e.what()).find("layer 1"), std::string::npos) << e.what();
  }
}

TEST(LearnLayout, WrongWeightCountIsRejected) {
  NetworkWeights nw = tiny_conv_weights();
  nw.layers[0].weights.pop_back();
  EXPECT_THROW(Model::from_weights(nw), ShapeError);
}

TEST(LearnLayout, ForwardRejectsWrongFeatureCount) {
  Model m = make_model(spec::cfn_net::kLayers, 1, "cfn");
  EXPECT_THROW(m.forward(Eigen::MatrixXf::Zero(2, 19), false), ShapeError);
  m.forward(Eigen::MatrixXf::Zero(2, 20), false);
  EXPECT_THROW(m.backward(Eigen::MatrixXf::Zero(2, 4)), ShapeError) << "backward needs a training forward";
}

TEST(LearnLayout, ShuffledOrderIsASeededPermutation) {
  const std::vector<std::size_t> a = shuffled_order(100, 5), b = shuffled_order(100, 5), c = shuffled_order(100, 6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_EQ(std::set<std::size_t>(a.begin(), a.end()).size(), 100u);
  const auto batches = minibatches(10, 4, 1);
  ASSERT_EQ(batches.size(), 3u);
  EXPECT_EQ(batches[2].size(), 2u);
}

}  // namespace
}  // namespace cfn::learn
