#include "host_sim/learn/trainer.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

#include "host_sim/learn/adam.hpp"
#include "host_sim/learn/loss.hpp"

namespace cfn::learn {

namespace {

float batch_loss(const TrainOptions& o, const Eigen::MatrixXf& pred, const Eigen::MatrixXf& target,
                 Eigen::MatrixXf* grad) {
  switch (o.loss) {
    case LossKind::WeightedL1: return weighted_l1_loss<float>(pred, target, o.weights, grad);
    case LossKind::WeightedL2: return weighted_l2_loss<float>(pred, target, o.weights, grad);
    case LossKind::L2: break;
  }
  return l2_loss<float>(pred, target, grad);
}

template <typename M>
void check(M& model, const Dataset& data, const TrainOptions& o, const char* which) {
  if (o.batch <= 0) throw std::invalid_argument("TrainOptions.batch must be positive");
  if (o.epochs < 0) throw std::invalid_argument("TrainOptions.epochs must not be negative");
  if (!(o.lr > 0.0f)) throw std::invalid_argument("TrainOptions.lr must be positive");
  if (o.loss != LossKind::L2 && o.weights.size() != model.output_size())
    throw std::invalid_argument("TrainOptions.weights has " + std::to_string(o.weights.size()) +
                                " entries, the model has " + std::to_string(model.output_size()) + " outputs");
  if (data.empty()) return;
  if (data.input_size() != model.input_size() || data.target_size() != model.output_size())
    throw std::invalid_argument(std::string(which) + " dataset is " + std::to_string(data.input_size()) + " -> " +
                                std::to_string(data.target_size()) + ", the model '" + model.name() + "' is " +
                                std::to_string(model.input_size()) + " -> " + std::to_string(model.output_size()));
}

template <typename M>
float evaluate_impl(M& model, const Dataset& data, const TrainOptions& o) {
  check(model, data, o, "evaluation");
  if (data.empty()) return std::numeric_limits<float>::quiet_NaN();
  double total = 0.0;
  for (std::size_t start = 0; start < data.size(); start += static_cast<std::size_t>(o.batch)) {
    std::vector<std::size_t> rows;
    for (std::size_t i = start; i < std::min(data.size(), start + static_cast<std::size_t>(o.batch)); ++i)
      rows.push_back(i);
    const Eigen::MatrixXf pred = model.forward(data.gather_inputs(rows), false);
    total += static_cast<double>(batch_loss(o, pred, data.gather_targets(rows), nullptr)) * rows.size();
  }
  return static_cast<float>(total / data.size());
}

template <typename M>
TrainReport train_impl(M& model, const Dataset& train, const Dataset& val, const TrainOptions& o,
                       const ProgressCallback& progress) {
  check(model, train, o, "training");
  check(model, val, o, "validation");
  if (train.empty()) throw std::invalid_argument("training dataset is empty");
  if (o.keep_best_validation && val.empty())
    throw std::invalid_argument("TrainOptions.keep_best_validation needs a validation set");
  model.set_dropout_seed(o.seed);
  Adam adam(o.lr);
  TrainReport report;
  std::vector<Eigen::MatrixXf> best;
  float best_val = std::numeric_limits<float>::infinity();
  for (int epoch = 0; epoch < o.epochs; ++epoch) {
    double total = 0.0;
    for (const std::vector<std::size_t>& rows : minibatches(train.size(), o.batch, o.seed + static_cast<uint64_t>(epoch))) {
      model.zero_grad();
      const Eigen::MatrixXf pred = model.forward(train.gather_inputs(rows), true);
      Eigen::MatrixXf grad;
      total += static_cast<double>(batch_loss(o, pred, train.gather_targets(rows), &grad)) * rows.size();
      model.backward(grad, false);
      adam.step(model);
    }
    EpochReport e;
    e.epoch = epoch;
    e.train_loss = static_cast<float>(total / train.size());
    e.val_loss = evaluate_impl(model, val, o);
    report.epochs.push_back(e);
    if (o.keep_best_validation && e.val_loss < best_val) {
      best_val = e.val_loss;
      report.best_epoch = epoch;
      best.clear();
      for (const auto& p : model.params()) best.push_back(*p.value);
    }
    if (progress) progress(e);
  }
  if (o.keep_best_validation && !best.empty()) {
    std::size_t i = 0;
    for (const auto& p : model.params()) *p.value = best[i++];
  }
  return report;
}

}  // namespace

TrainReport train_regression(Model& model, const Dataset& train, const Dataset& val, const TrainOptions& options,
                             const ProgressCallback& progress) {
  return train_impl(model, train, val, options, progress);
}
TrainReport train_regression(End2EndModel& model, const Dataset& train, const Dataset& val,
                             const TrainOptions& options, const ProgressCallback& progress) {
  return train_impl(model, train, val, options, progress);
}
float evaluate(Model& model, const Dataset& data, const TrainOptions& options) {
  return evaluate_impl(model, data, options);
}
float evaluate(End2EndModel& model, const Dataset& data, const TrainOptions& options) {
  return evaluate_impl(model, data, options);
}

}  // namespace cfn::learn
