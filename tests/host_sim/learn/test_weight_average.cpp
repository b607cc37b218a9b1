// The moving average of a model's weights and the uniform average of several networks
// (host_sim/learn/weight_average.hpp).
#include "host_sim/learn/weight_average.hpp"

#include <gtest/gtest.h>

#include <array>

using namespace cfn;
using namespace cfn::learn;

namespace {

Model small_model(uint64_t seed) { return make_model(std::array<spec::Layer, 1>{spec::dense(3, 2, false)}, seed); }

// Every parameter of `m` set to `v`.
void fill(Model& m, float v) {
  for (auto& p : m.params()) p.value->setConstant(v);
}

}  // namespace

TEST(WeightAverage, FirstUpdateCopiesTheModelThenEachUpdateMovesByOneMinusDecay) {
  WeightAverage avg(0.75);
  Model m = small_model(1);
  const NetworkWeights first = m.weights();
  avg.update(m);
  EXPECT_EQ(avg.weights().layers[0].weights, first.layers[0].weights);
  fill(m, 1.0f);
  avg.update(m);  // 0.75 * first + 0.25 * 1
  const NetworkWeights a = avg.weights();
  for (std::size_t i = 0; i < a.layers[0].weights.size(); ++i)
    EXPECT_FLOAT_EQ(a.layers[0].weights[i], 0.75f * first.layers[0].weights[i] + 0.25f);
  for (float b : a.layers[0].bias) EXPECT_FLOAT_EQ(b, 0.25f);  // biases start at zero
  EXPECT_EQ(avg.updates(), 2);
}

TEST(WeightAverage, ConvergesToWeightsHeldConstant) {
  WeightAverage avg(0.9);
  Model m = small_model(2);
  avg.update(m);
  fill(m, -0.5f);
  for (int i = 0; i < 400; ++i) avg.update(m);  // 0.9^400 of the start is left: ~1e-18
  const NetworkWeights a = avg.weights();  // held: a range-for would not keep the temporary alive
  for (float w : a.layers[0].weights) EXPECT_NEAR(w, -0.5f, 1e-6f);
}

TEST(WeightAverage, ReadingTheAverageLeavesTheModelAsItWas) {
  WeightAverage avg(0.5);
  Model m = small_model(3);
  const NetworkWeights before = m.weights();
  avg.update(m);
  fill(m, 2.0f);
  avg.update(m);
  (void)avg.weights();
  const NetworkWeights after = m.weights();
  for (float w : after.layers[0].weights) EXPECT_EQ(w, 2.0f);
  EXPECT_NE(avg.weights().layers[0].weights, before.layers[0].weights);
}

TEST(WeightAverage, RejectsADecayOutsideZeroToOneAndAnEmptyAverage) {
  EXPECT_THROW(WeightAverage(0.0), std::invalid_argument);
  EXPECT_THROW(WeightAverage(1.0), std::invalid_argument);
  EXPECT_THROW(WeightAverage(-0.1), std::invalid_argument);
  EXPECT_THROW(WeightAverage(0.5).weights(), std::logic_error);
}

TEST(WeightAverage, RejectsAModelOfAnotherShape) {
  WeightAverage avg(0.5);
  Model a = small_model(4);
  avg.update(a);
  Model b = make_model(std::array<spec::Layer, 1>{spec::dense(4, 2, false)}, 4);
  EXPECT_THROW(avg.update(b), ShapeError);
}

TEST(UniformAverage, EachWeightAndBiasIsTheMeanOfTheNetworks) {
  Model a = small_model(5), b = small_model(6), c = small_model(7);
  fill(c, 0.5f);
  const NetworkWeights wa = a.weights(), wb = b.weights(), wc = c.weights();
  const NetworkWeights mean = uniform_average({wa, wb, wc});
  ASSERT_EQ(mean.layers.size(), 1u);
  const auto& w = mean.layers[0].weights;
  ASSERT_EQ(w.size(), wa.layers[0].weights.size());
  for (std::size_t k = 0; k < w.size(); ++k)
    EXPECT_FLOAT_EQ(w[k], (wa.layers[0].weights[k] + wb.layers[0].weights[k] + 0.5f) / 3.0f);
  for (float v : mean.layers[0].bias) EXPECT_FLOAT_EQ(v, 0.5f / 3.0f);  // a's and b's biases start at zero
  EXPECT_EQ(mean.name, wa.name);
  // One network is its own mean, and the order of the networks does not change the mean.
  EXPECT_EQ(uniform_average({wa}).layers[0].weights, wa.layers[0].weights);
  const NetworkWeights reversed = uniform_average({wc, wb, wa});
  for (std::size_t k = 0; k < w.size(); ++k) EXPECT_FLOAT_EQ(reversed.layers[0].weights[k], w[k]);
}

TEST(UniformAverage, RejectsNoNetworkAnotherShapeAndAnotherName) {
  EXPECT_THROW(uniform_average({}), std::invalid_argument);
  const NetworkWeights a = small_model(8).weights();
  const NetworkWeights wider = make_model(std::array<spec::Layer, 1>{spec::dense(4, 2, false)}, 8).weights();
  EXPECT_THROW(uniform_average({a, wider}), ShapeError);
  const NetworkWeights deeper =
      make_model(std::array<spec::Layer, 2>{spec::dense(3, 2, true), spec::dense(2, 2, false)}, 8).weights();
  EXPECT_THROW(uniform_average({a, deeper}), ShapeError);
  NetworkWeights renamed = a;
  renamed.name = "something-else";
  try {
    uniform_average({a, renamed});
    FAIL() << "a network of another name was averaged";
  } catch (const ShapeError& e) {
    EXPECT_NE(std::string(e.what()).find("network 2"), std::string::npos) << e.what();
  }
}
