// Finite-difference gradient checks, in double, of every layer kind and both losses: the
// analytic backward() must match central differences of the forward pass.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "host_sim/learn/loss.hpp"
#include "host_sim/learn/model.hpp"

namespace cfn::learn {
namespace {

using Mat = MatrixT<double>;
using Vec = VectorT<double>;
constexpr double kStep = 1e-6;
constexpr double kRelTolerance = 1e-5;
constexpr double kAbsTolerance = 1e-8;

Mat random_mat(Eigen::Index r, Eigen::Index c, uint64_t seed, double lo = -1.0, double hi = 1.0) {
  Rng rng(seed);
  Mat m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = lo + (hi - lo) * rng.uniform();
  return m;
}

void expect_close(double analytic, double numeric, const std::string& what) {
  const double err = std::abs(analytic - numeric);
  const double scale = std::abs(analytic) + std::abs(numeric);
  EXPECT_TRUE(err <= kAbsTolerance || err <= kRelTolerance * scale)
      << what << ": analytic " << analytic << " numeric " << numeric;
}

// Perturbs every entry of `x`, evaluates `loss` on both sides and compares with `analytic`.
void check_entries(Mat& x, const Mat& analytic, const std::function<double()>& loss, const std::string& what) {
  ASSERT_EQ(x.rows(), analytic.rows()) << what;
  ASSERT_EQ(x.cols(), analytic.cols()) << what;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double saved = x.data()[i];
    x.data()[i] = saved + kStep;
    const double up = loss();
    x.data()[i] = saved - kStep;
    const double down = loss();
    x.data()[i] = saved;
    expect_close(analytic.data()[i], (up - down) / (2 * kStep), what + "[" + std::to_string(i) + "]");
  }
}

// Loss = sum(R .* forward(X)) so the check isolates the layers; the losses have their own tests.
template <typename M>
void check_model(M& model, Mat input, uint64_t seed, uint64_t dropout_seed = 99) {
  model.set_dropout_seed(dropout_seed);
  const Mat probe = random_mat(input.rows(), model.output_size(), seed + 1);
  auto loss = [&]() {
    model.set_dropout_seed(dropout_seed);  // the same dropout mask for every evaluation
    return probe.cwiseProduct(model.forward(input, true)).sum();
  };
  model.zero_grad();
  loss();
  const Mat input_grad = model.backward(probe);
  for (auto& p : model.params()) {
    const Mat analytic = *p.grad;
    check_entries(*p.value, analytic, loss, p.name);
  }
  check_entries(input, input_grad, loss, "input");
}

spec::Layer conv_layer(int h, int w, int c, int out_c, int k, int stride, int pad, bool relu) {
  return spec::Layer{spec::Op::Conv2d, h, w, c, out_c, k, stride, pad, relu, false};
}

TEST(LearnGradients, ConvolutionStride2Padding1MatchesFiniteDifferences) {
  BasicModel<double> m("conv", {conv_layer(7, 6, 3, 4, 3, 2, 1, false)}, 11);
  // Non-zero biases so the bias gradient is exercised away from the initial state.
  for (auto& p : m.params()) *p.value = random_mat(p.value->rows(), p.value->cols(), 5);
  check_model(m, random_mat(3, 7 * 6 * 3, 12), 13);
}

TEST(LearnGradients, Convolution5x5Pad2OnOddSizeMatchesFiniteDifferences) {
  BasicModel<double> m("conv5", {conv_layer(9, 8, 1, 3, 5, 2, 2, false)}, 21);
  check_model(m, random_mat(2, 9 * 8, 22), 23);
}

TEST(LearnGradients, DenseMatchesFiniteDifferences) {
  BasicModel<double> m("dense", {spec::dense(6, 4, false)}, 31);
  for (auto& p : m.params()) *p.value = random_mat(p.value->rows(), p.value->cols(), 5);
  check_model(m, random_mat(5, 6, 32), 33);
}

TEST(LearnGradients, ReluPassesGradientOnlyWherePositive) {
  BasicModel<double> m("relu", {spec::dense(6, 8, true)}, 41);
  const Mat x = random_mat(4, 6, 42);
  const Mat y = m.forward(x, false);
  EXPECT_GT((y.array() == 0.0).count(), 0) << "the check needs some inactive units";
  EXPECT_GT((y.array() > 0.0).count(), 0) << "the check needs some active units";
  check_model(m, x, 43);
}

TEST(LearnGradients, DropoutWithAFixedMaskMatchesFiniteDifferences) {
  BasicModel<double> m("dropout", {spec::dense(6, 40, false, true), spec::dense(40, 3, false)}, 51);
  const Mat x = random_mat(4, 6, 52);
  check_model(m, x, 53, 7);
}

TEST(LearnGradients, DropoutZeroesAboutHalfAndDoublesTheRest) {
  BasicModel<double> m("dropout", {spec::dense(10, 1000, false, true)}, 61);
  for (auto& p : m.params()) {
    if (p.name == "layer0.weight") p.value->setZero();
    else p.value->setOnes();  // every pre-dropout activation is 1
  }
  const Mat y = m.forward(Mat::Zero(4, 10), true);
  const double zeros = static_cast<double>((y.array() == 0.0).count());
  EXPECT_EQ((y.array() == 0.0).count() + (y.array() == 2.0).count(), y.size());
  EXPECT_NEAR(zeros / static_cast<double>(y.size()), 0.5, 0.03);
  EXPECT_TRUE(m.forward(Mat::Zero(4, 10), false).isOnes()) << "no dropout at inference";
}

TEST(LearnGradients, ConvReluDropoutDenseChainMatchesFiniteDifferences) {
  const spec::Layer c1 = conv_layer(8, 10, 2, 3, 3, 2, 1, true);
  const spec::Layer c2 = spec::next_conv(c1, 4, 3);
  BasicModel<double> m("chain", {c1, c2, spec::dense(c2.out_size(), 12, true, true), spec::dense(12, 3, false)}, 71);
  for (auto& p : m.params())
    if (p.name.find("bias") != std::string::npos) *p.value = random_mat(p.value->rows(), 1, 72, 0.0, 0.3);
  check_model(m, random_mat(3, c1.in_size(), 73), 74);
}

TEST(LearnGradients, End2EndConcatPassesGradientsToTrunkHeadAndState) {
  const spec::Layer c1 = conv_layer(6, 8, 1, 3, 3, 2, 1, true);
  const int state = 2;
  BasicEnd2EndModel<double> m({c1}, {spec::dense(c1.out_size() + state, 6, true, true), spec::dense(6, 2, false)}, 81);
  ASSERT_EQ(m.state_size(), state);
  for (auto& p : m.params())
    if (p.name.find("bias") != std::string::npos) *p.value = random_mat(p.value->rows(), 1, 82, 0.0, 0.3);
  check_model(m, random_mat(3, m.input_size(), 83), 84);
}

TEST(LearnGradients, L2LossGradientMatchesFiniteDifferences) {
  Mat pred = random_mat(4, 3, 91);
  const Mat target = random_mat(4, 3, 92);
  Mat grad;
  const double value = l2_loss<double>(pred, target, &grad);
  EXPECT_NEAR(value, (pred - target).squaredNorm() / 12.0, 1e-12);
  check_entries(pred, grad, [&]() { return l2_loss<double>(pred, target, nullptr); }, "l2");
}

TEST(LearnGradients, WeightedL1LossGradientMatchesFiniteDifferences) {
  Mat pred = random_mat(4, 3, 101);
  const Mat target = random_mat(4, 3, 102);
  Vec w(3);
  w << 0.5, 2.0, 3.0;
  Mat grad;
  const double value = weighted_l1_loss<double>(pred, target, w, &grad);
  EXPECT_NEAR(value, ((pred - target).cwiseAbs() * w).sum() / 12.0, 1e-12);
  check_entries(pred, grad, [&]() { return weighted_l1_loss<double>(pred, target, w, nullptr); }, "weighted_l1");
}

TEST(LearnGradients, WeightedL2LossGradientMatchesFiniteDifferences) {
  Mat pred = random_mat(4, 3, 111);
  const Mat target = random_mat(4, 3, 112);
  Vec w(3);
  w << 0.5, 2.0, 3.0;
  Mat grad;
  const double value = weighted_l2_loss<double>(pred, target, w, &grad);
  EXPECT_NEAR(value, ((pred - target).array().square().matrix() * w).sum() / 12.0, 1e-12);
  check_entries(pred, grad, [&]() { return weighted_l2_loss<double>(pred, target, w, nullptr); }, "weighted_l2");
  // Unit weights are plain L2.
  Mat grad_l2;
  EXPECT_NEAR(weighted_l2_loss<double>(pred, target, Vec::Ones(3), nullptr), l2_loss<double>(pred, target, &grad_l2),
              1e-12);
  Mat grad_unit;
  weighted_l2_loss<double>(pred, target, Vec::Ones(3), &grad_unit);
  EXPECT_LT((grad_unit - grad_l2).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(LearnGradients, LossesRejectMismatchedShapes) {
  const Mat a = Mat::Zero(2, 3), b = Mat::Zero(3, 2);
  EXPECT_THROW(l2_loss<double>(a, b, nullptr), ShapeError);
  EXPECT_THROW(weighted_l1_loss<double>(a, a, Vec::Ones(2), nullptr), ShapeError);
  EXPECT_THROW(weighted_l2_loss<double>(a, a, Vec::Ones(2), nullptr), ShapeError);
}

}  // namespace
}  // namespace cfn::learn
