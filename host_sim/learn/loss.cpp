#include "host_sim/learn/loss.hpp"

#include <string>

namespace cfn::learn {

namespace {
template <typename S>
void check_same(const char* loss, const MatrixT<S>& pred, const MatrixT<S>& target) {
  if (pred.rows() != target.rows() || pred.cols() != target.cols() || pred.size() == 0)
    throw ShapeError(std::string(loss) + ": prediction " + std::to_string(pred.rows()) + " x " +
                     std::to_string(pred.cols()) + " and target " + std::to_string(target.rows()) + " x " +
                     std::to_string(target.cols()) + " must be the same non-empty shape");
}

template <typename S>
void check_weights(const char* loss, const MatrixT<S>& pred, const VectorT<S>& weights) {
  if (weights.size() != pred.cols())
    throw ShapeError(std::string(loss) + ": " + std::to_string(weights.size()) + " weights for " +
                     std::to_string(pred.cols()) + " outputs");
}
}  // namespace

template <typename S>
S l2_loss(const MatrixT<S>& pred, const MatrixT<S>& target, MatrixT<S>* grad) {
  check_same("l2_loss", pred, target);
  const S scale = S(1) / static_cast<S>(pred.size());
  const MatrixT<S> diff = pred - target;
  if (grad) *grad = (S(2) * scale) * diff;
  return diff.squaredNorm() * scale;
}

template <typename S>
S weighted_l1_loss(const MatrixT<S>& pred, const MatrixT<S>& target, const VectorT<S>& weights,
                   MatrixT<S>* grad) {
  check_same("weighted_l1_loss", pred, target);
  check_weights("weighted_l1_loss", pred, weights);
  const S scale = S(1) / static_cast<S>(pred.size());
  const MatrixT<S> diff = pred - target;
  if (grad) {
    *grad = diff.array().sign().matrix() * weights.asDiagonal();
    *grad *= scale;
  }
  return (diff.cwiseAbs() * weights).sum() * scale;
}

template <typename S>
S weighted_l2_loss(const MatrixT<S>& pred, const MatrixT<S>& target, const VectorT<S>& weights,
                   MatrixT<S>* grad) {
  check_same("weighted_l2_loss", pred, target);
  check_weights("weighted_l2_loss", pred, weights);
  const S scale = S(1) / static_cast<S>(pred.size());
  const MatrixT<S> weighted = (pred - target) * weights.asDiagonal();  // w_j * diff, column by column
  if (grad) *grad = (S(2) * scale) * weighted;
  return (pred - target).cwiseProduct(weighted).sum() * scale;
}

template float l2_loss<float>(const MatrixT<float>&, const MatrixT<float>&, MatrixT<float>*);
template double l2_loss<double>(const MatrixT<double>&, const MatrixT<double>&, MatrixT<double>*);
template float weighted_l1_loss<float>(const MatrixT<float>&, const MatrixT<float>&, const VectorT<float>&,
                                       MatrixT<float>*);
template double weighted_l1_loss<double>(const MatrixT<double>&, const MatrixT<double>&, const VectorT<double>&,
                                         MatrixT<double>*);
template float weighted_l2_loss<float>(const MatrixT<float>&, const MatrixT<float>&, const VectorT<float>&,
                                       MatrixT<float>*);
template double weighted_l2_loss<double>(const MatrixT<double>&, const MatrixT<double>&, const VectorT<double>&,
                                         MatrixT<double>*);

}  // namespace cfn::learn
