// Regression losses. Both are means over every element of the batch (samples x outputs), so
// their size does not depend on the batch size:
//   l2_loss          = 1/(N*D) * sum (pred - target)^2
//   weighted_l1_loss = 1/(N*D) * sum w_j * |pred - target|     (w_j per output column)
//   weighted_l2_loss = 1/(N*D) * sum w_j * (pred - target)^2   (w_j per output column)
// If grad is not null it receives d loss / d pred (same shape as pred). The L1 gradient at an
// exact tie (pred == target) is taken as 0.
#pragma once

#include "host_sim/learn/model.hpp"

namespace cfn::learn {

template <typename S>
S l2_loss(const MatrixT<S>& pred, const MatrixT<S>& target, MatrixT<S>* grad);

template <typename S>
S weighted_l1_loss(const MatrixT<S>& pred, const MatrixT<S>& target, const VectorT<S>& weights,
                   MatrixT<S>* grad);

template <typename S>
S weighted_l2_loss(const MatrixT<S>& pred, const MatrixT<S>& target, const VectorT<S>& weights,
                   MatrixT<S>* grad);

// Float spellings, so a null grad needs no explicit template argument.
inline float l2_loss(const Eigen::MatrixXf& pred, const Eigen::MatrixXf& target, Eigen::MatrixXf* grad = nullptr) {
  return l2_loss<float>(pred, target, grad);
}
inline float weighted_l1_loss(const Eigen::MatrixXf& pred, const Eigen::MatrixXf& target,
                              const Eigen::VectorXf& weights, Eigen::MatrixXf* grad = nullptr) {
  return weighted_l1_loss<float>(pred, target, weights, grad);
}
inline float weighted_l2_loss(const Eigen::MatrixXf& pred, const Eigen::MatrixXf& target,
                              const Eigen::VectorXf& weights, Eigen::MatrixXf* grad = nullptr) {
  return weighted_l2_loss<float>(pred, target, weights, grad);
}

}  // namespace cfn::learn
