// Training behaviour: Adam on a linear problem, a small CNN locating a bright square in a
// 64x48 frame, the trainer's reports, and bit-for-bit determinism from the seed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "host_sim/learn/adam.hpp"
#include "host_sim/learn/loss.hpp"
#include "host_sim/learn/trainer.hpp"

namespace cfn::learn {
namespace {

Eigen::MatrixXf random_mat(Eigen::Index r, Eigen::Index c, uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXf m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(2.0 * rng.uniform() - 1.0);
  return m;
}

// y = A x + b with fixed A, b: a dense layer can fit it exactly.
Dataset linear_problem(int samples, uint64_t seed) {
  const Eigen::MatrixXf a = random_mat(3, 8, 1000);
  const Eigen::VectorXf b = random_mat(3, 1, 1001);
  const Eigen::MatrixXf x = random_mat(samples, 8, seed);
  Dataset d(8, 3);
  d.append_rows(x, (x * a.transpose()).rowwise() + b.transpose());
  return d;
}

TEST(LearnTraining, AdamCutsTheLossOfALinearProblemByAHundred) {
  const Dataset data = linear_problem(64, 1);
  Model m = make_model(std::array<spec::Layer, 1>{spec::dense(8, 3, false)}, 2);
  Adam adam(0.05f);
  const Eigen::MatrixXf x = data.inputs(), t = data.targets();
  Eigen::MatrixXf grad;
  const float first = l2_loss<float>(m.forward(x, false), t, nullptr);
  for (int step = 0; step < 300; ++step) {
    m.zero_grad();
    l2_loss<float>(m.forward(x, true), t, &grad);
    m.backward(grad, false);
    adam.step(m);
  }
  const float last = l2_loss<float>(m.forward(x, false), t, nullptr);
  EXPECT_LT(last, first / 100.0f) << "first " << first << " last " << last;
}

// A 64x48 gray frame (values 0..1) with a bright 6x6 square; target its centre in [-1, 1].
Dataset bright_squares(int samples, uint64_t seed) {
  Rng rng(seed);
  Dataset d(spec::kFrameWidth * spec::kFrameHeight, 2);
  Eigen::VectorXf frame(spec::kFrameWidth * spec::kFrameHeight), target(2);
  for (int s = 0; s < samples; ++s) {
    const int x0 = static_cast<int>(rng.below(spec::kFrameWidth - 6));
    const int y0 = static_cast<int>(rng.below(spec::kFrameHeight - 6));
    for (int i = 0; i < frame.size(); ++i) frame[i] = static_cast<float>(0.1 * rng.uniform());
    for (int y = y0; y < y0 + 6; ++y)
      for (int x = x0; x < x0 + 6; ++x) frame[y * spec::kFrameWidth + x] = 1.0f;
    target << (x0 + 3.0f) / 32.0f - 1.0f, (y0 + 3.0f) / 24.0f - 1.0f;
    d.append(frame, target);
  }
  return d;
}

// Adam's update is plain IEEE arithmetic, so its bits do not depend on the CPU: the same
// three steps computed one element at a time with std::sqrt (correctly rounded everywhere)
// give the same weights to the bit. Eigen's own float .sqrt() would not: under
// EIGEN_FAST_MATH it is RSQRTPS and a Newton step, whose low bits the ISA leaves to the CPU
// and which is off from the exact root by an ulp for many of these inputs. The second
// moments span many octaves so that every exponent range of the root is met.
TEST(LearnTraining, AdamStepIsCorrectlyRoundedArithmeticNotAnApproximateRoot) {
  constexpr int kN = 4096;
  Rng rng(7);
  Eigen::MatrixXf value(64, kN / 64), grad(64, kN / 64);
  for (int i = 0; i < kN; ++i) {
    value.data()[i] = static_cast<float>(2.0 * rng.uniform() - 1.0);
    grad.data()[i] = static_cast<float>((2.0 * rng.uniform() - 1.0) * std::pow(10.0, 8.0 * rng.uniform() - 5.0));
  }
  const float lr = 1e-3f, b1 = 0.9f, b2 = 0.999f, eps = 1e-8f;
  std::vector<float> ref(value.data(), value.data() + kN), m(kN, 0.0f), v(kN, 0.0f);
  Adam adam(lr, b1, b2, eps);
  const std::vector<Param> params{{"w", &value, &grad}};
  for (int t = 1; t <= 3; ++t) {
    adam.step(params);
    const float c1 = 1.0f - static_cast<float>(std::pow(static_cast<double>(b1), t));
    const float c2 = 1.0f - static_cast<float>(std::pow(static_cast<double>(b2), t));
    for (int i = 0; i < kN; ++i) {
      const float g = grad.data()[i];
      m[i] = b1 * m[i] + (1.0f - b1) * g;
      v[i] = b2 * v[i] + (1.0f - b2) * (g * g);
      ref[i] -= lr * (m[i] / c1) / (std::sqrt(v[i] / c2) + eps);
    }
  }
  int differ = 0;
  for (int i = 0; i < kN; ++i) differ += value.data()[i] != ref[i];
  EXPECT_EQ(differ, 0) << differ << " of " << kN << " weights differ from the exact update";
}

TEST(LearnTraining, SmallCnnLearnsWhereTheBrightSquareIs) {
  constexpr spec::Layer c1 = spec::conv(spec::kFrameHeight, spec::kFrameWidth, 1, 8, 5);
  constexpr spec::Layer c2 = spec::next_conv(c1, 12, 3);
  constexpr spec::Layer c3 = spec::next_conv(c2, 16, 3);
  Model m = make_model(std::array<spec::Layer, 5>{c1, c2, c3, spec::dense(c3.out_size(), 32, true),
                                                  spec::dense(32, 2, false)},
                       3, "square");
  const Dataset train = bright_squares(640, 4), val = bright_squares(128, 5);
  // Predicting the mean position is the baseline any learning must beat by far.
  const Eigen::MatrixXf vt = val.targets();
  const Eigen::RowVectorXf mean = train.targets().colwise().mean();
  const float baseline = (vt.rowwise() - mean).squaredNorm() / static_cast<float>(vt.size());
  TrainOptions o;
  o.epochs = 8;  // 8 x 40 = 320 Adam steps
  o.batch = 16;
  o.lr = 1e-3f;
  o.seed = 6;
  const TrainReport r = train_regression(m, train, val, o);
  ASSERT_EQ(r.epochs.size(), 8u);
  EXPECT_LT(r.epochs.back().val_loss, 0.1f * baseline)
      << "baseline " << baseline << " first epoch " << r.epochs.front().val_loss << " last " << r.epochs.back().val_loss;
  std::printf("bright square: baseline %.4f, val loss epoch 1 %.4f, epoch 8 %.4f\n", baseline,
              r.epochs.front().val_loss, r.epochs.back().val_loss);
  EXPECT_LT(r.epochs.back().train_loss, r.epochs.front().train_loss);
}

TEST(LearnTraining, SameSeedGivesIdenticalWeightsAndADifferentSeedDoesNot) {
  const Dataset train = linear_problem(100, 7), val = linear_problem(20, 8);
  auto run = [&](uint64_t seed) {
    Model m = make_model(spec::cfn_net::kLayers, 9, "cfn");  // has dropout
    Dataset tr(spec::cfn_net::kInputs, spec::kStickValues);
    for (std::size_t i = 0; i < train.size(); ++i) {
      Eigen::VectorXf in = Eigen::VectorXf::Zero(spec::cfn_net::kInputs), tg(spec::kStickValues);
      for (int j = 0; j < 8; ++j) in[j] = train.input_row(i)[j];
      tg << train.target_row(i)[0], train.target_row(i)[1], train.target_row(i)[2], 0.5f;
      tr.append(in, tg);
    }
    TrainOptions o;
    o.epochs = 3;
    o.batch = 8;
    o.seed = seed;
    train_regression(m, tr, Dataset(), o);
    return m.weights();
  };
  const NetworkWeights a = run(1), b = run(1), c = run(2);
  ASSERT_EQ(a.layers.size(), b.layers.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.layers.size(); ++i) {
    EXPECT_EQ(a.layers[i].weights, b.layers[i].weights) << "layer " << i;
    EXPECT_EQ(a.layers[i].bias, b.layers[i].bias) << "layer " << i;
    differs = differs || a.layers[i].weights != c.layers[i].weights;
  }
  EXPECT_TRUE(differs) << "the seed must change the batch order and dropout masks";
  (void)val;
}

// Eigen sizes a product's depth blocks from the CPU's L1 data cache, and the float sums round
// block by block. A CPU whose L1 is 32 KiB and one with 48 KiB are told apart here by setting
// the sizes Eigen reads before each run: the model pins its own, so the weights are the same.
// A 700-input layer (the depth of the perception head's products) is split into blocks of 504
// with 32 KiB and not at all with 48 KiB, so without the pin the weights differ.
TEST(LearnTraining, WeightsDoNotDependOnTheCpuCacheSizesEigenBlocksFor) {
  const std::vector<spec::Layer> layers{spec::dense(700, 48, true), spec::dense(48, 4, false)};
  const Eigen::MatrixXf x = random_mat(64, 700, 21), y = random_mat(64, 4, 22);
  Dataset d(700, 4);
  d.append_rows(x, y);
  auto run = [&](std::ptrdiff_t l1_bytes) {
    Eigen::setCpuCacheSizes(l1_bytes, 512 * 1024, 8 * 1024 * 1024);
    Model m("wide", layers, 5);
    TrainOptions o;
    o.epochs = 2;
    o.batch = 32;
    o.seed = 3;
    train_regression(m, d, Dataset(), o);
    return m.weights();
  };
  const NetworkWeights small_l1 = run(32 * 1024), large_l1 = run(48 * 1024);
  pin_gemm_blocking();
  for (std::size_t i = 0; i < small_l1.layers.size(); ++i) {
    EXPECT_EQ(small_l1.layers[i].weights, large_l1.layers[i].weights) << "layer " << i;
    EXPECT_EQ(small_l1.layers[i].bias, large_l1.layers[i].bias) << "layer " << i;
  }
}

TEST(LearnTraining, TrainerReportsEveryEpochAndWeightedL1Falls) {
  const Dataset train = linear_problem(64, 11), val = linear_problem(32, 12);
  Model m = make_model(std::array<spec::Layer, 2>{spec::dense(8, 16, true), spec::dense(16, 3, false)}, 13);
  TrainOptions o;
  o.epochs = 30;
  o.batch = 16;
  o.lr = 1e-2f;
  o.loss = LossKind::WeightedL1;
  o.weights = Eigen::Vector3f(1.0f, 2.0f, 0.5f);
  std::vector<int> seen;
  const TrainReport r = train_regression(m, train, val, o, [&](const EpochReport& e) { seen.push_back(e.epoch); });
  ASSERT_EQ(seen.size(), 30u);
  EXPECT_EQ(seen.front(), 0);
  EXPECT_EQ(seen.back(), 29);
  EXPECT_LT(r.epochs.back().val_loss, 0.3f * r.epochs.front().val_loss);
  EXPECT_NEAR(r.epochs.back().val_loss, evaluate(m, val, o), 1e-6f);
}

// A one-unit bottleneck cannot fit three independent outputs at once: weighted L2 decides which
// it fits, so the output given the weight ends with the smaller error.
TEST(LearnTraining, WeightedL2FitsTheWeightedOutputBetterWhenTheNetworkCannotFitAll) {
  const Dataset train = linear_problem(128, 31);
  const auto column_error = [&](const Eigen::Vector3f& w, int column) {
    Model m = make_model(std::array<spec::Layer, 2>{spec::dense(8, 1, false), spec::dense(1, 3, false)}, 32);
    TrainOptions o;
    o.epochs = 60;
    o.batch = 16;
    o.lr = 1e-2f;
    o.loss = LossKind::WeightedL2;
    o.weights = w;
    train_regression(m, train, Dataset(), o);
    return (m.forward(train.inputs(), false).col(column) - train.targets().col(column)).squaredNorm();
  };
  const float on_first = column_error(Eigen::Vector3f(50.0f, 1.0f, 1.0f), 0);
  const float on_second = column_error(Eigen::Vector3f(1.0f, 50.0f, 1.0f), 0);
  EXPECT_LT(on_first, 0.5f * on_second) << "weight on output 0: " << on_first << ", on output 1: " << on_second;
}

TEST(LearnTraining, KeepBestValidationEndsWithTheLowestValidationEpochNotTheLast) {
  // Validation targets are the negated training targets: the better the fit, the worse the
  // validation, so the best epoch is an early one.
  const Dataset train = linear_problem(64, 21);
  Dataset val(8, 3);
  val.append_rows(train.inputs(), -train.targets());
  Model m = make_model(std::array<spec::Layer, 2>{spec::dense(8, 16, true), spec::dense(16, 3, false)}, 22);
  TrainOptions o;
  o.epochs = 12;
  o.batch = 16;
  o.lr = 1e-2f;
  o.keep_best_validation = true;
  const TrainReport r = train_regression(m, train, val, o);
  float best = r.epochs.front().val_loss;
  int arg = 0;
  for (const EpochReport& e : r.epochs)
    if (e.val_loss < best) best = e.val_loss, arg = e.epoch;
  ASSERT_LT(arg, o.epochs - 1) << "the construction must make an earlier epoch the best";
  EXPECT_EQ(r.best_epoch, arg);
  EXPECT_NEAR(evaluate(m, val, o), best, 1e-6f);
  EXPECT_GT(r.epochs.back().val_loss, best * 1.05f);
  o.keep_best_validation = true;
  EXPECT_THROW(train_regression(m, train, Dataset(8, 3), o), std::invalid_argument) << "no validation set";
}

TEST(LearnTraining, TrainerRejectsDatasetsThatDoNotFitTheModel) {
  Model m = make_model(spec::cfn_net::kLayers, 1, "cfn");
  TrainOptions o;
  EXPECT_THROW(train_regression(m, linear_problem(10, 1), Dataset(), o), std::invalid_argument);
  o.loss = LossKind::WeightedL1;  // no weights given
  Dataset ok(spec::cfn_net::kInputs, spec::kStickValues);
  ok.append(std::vector<float>(spec::cfn_net::kInputs, 0.0f), std::vector<float>(spec::kStickValues, 0.0f));
  EXPECT_THROW(train_regression(m, ok, Dataset(), o), std::invalid_argument);
  o.loss = LossKind::WeightedL2;
  o.weights = Eigen::VectorXf::Ones(spec::kStickValues + 1);
  EXPECT_THROW(train_regression(m, ok, Dataset(), o), std::invalid_argument);
}

TEST(LearnTraining, End2EndTrainsOnFramePlusStateRows) {
  constexpr spec::Layer c1 = spec::conv(12, 16, 1, 4, 3);
  End2EndModel m(std::vector<spec::Layer>{c1}, {spec::dense(c1.out_size() + 2, 16, true, true), spec::dense(16, 1, false)}, 3);
  // Target = the sum of the two state values: learnable only through the concatenated state.
  Rng rng(4);
  Dataset d(m.input_size(), 1);
  for (int s = 0; s < 200; ++s) {
    Eigen::VectorXf in(m.input_size());
    for (int i = 0; i < in.size(); ++i) in[i] = static_cast<float>(rng.uniform());
    Eigen::VectorXf t(1);
    t << in[m.frame_size()] + in[m.frame_size() + 1];
    d.append(in, t);
  }
  TrainOptions o;
  o.epochs = 60;
  o.batch = 20;
  o.lr = 1e-2f;
  const TrainReport r = train_regression(m, d, d, o);
  EXPECT_LT(r.epochs.back().val_loss, 0.1f * r.epochs.front().val_loss)
      << r.epochs.front().val_loss << " -> " << r.epochs.back().val_loss;
}

}  // namespace
}  // namespace cfn::learn
