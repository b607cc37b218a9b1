#include "host_sim/learn/adam.hpp"

#include <cmath>
#include <string>

namespace cfn::learn {

template <typename S>
BasicAdam<S>::BasicAdam(S lr, S beta1, S beta2, S eps) : lr_(lr), beta1_(beta1), beta2_(beta2), eps_(eps) {
  if (!(lr > S(0))) throw ShapeError("Adam: learning rate must be positive");
  if (!(beta1 >= S(0) && beta1 < S(1))) throw ShapeError("Adam: beta1 must be in [0, 1)");
  if (!(beta2 >= S(0) && beta2 < S(1))) throw ShapeError("Adam: beta2 must be in [0, 1)");
  if (!(eps > S(0))) throw ShapeError("Adam: eps must be positive");
}

template <typename S>
void BasicAdam<S>::step(const std::vector<BasicParam<S>>& params) {
  if (m_.empty()) {
    for (const BasicParam<S>& p : params) {
      m_.push_back(MatrixT<S>::Zero(p.value->rows(), p.value->cols()));
      v_.push_back(MatrixT<S>::Zero(p.value->rows(), p.value->cols()));
    }
  }
  if (m_.size() != params.size())
    throw ShapeError("Adam: " + std::to_string(params.size()) + " parameters, this optimiser was set up for " +
                     std::to_string(m_.size()));
  ++t_;
  const S c1 = S(1) - static_cast<S>(std::pow(static_cast<double>(beta1_), static_cast<double>(t_)));
  const S c2 = S(1) - static_cast<S>(std::pow(static_cast<double>(beta2_), static_cast<double>(t_)));
  for (std::size_t i = 0; i < params.size(); ++i) {
    MatrixT<S>& value = *params[i].value;
    const MatrixT<S>& grad = *params[i].grad;
    if (value.rows() != m_[i].rows() || value.cols() != m_[i].cols() || grad.rows() != value.rows() ||
        grad.cols() != value.cols())
      throw ShapeError("Adam: parameter " + params[i].name + " changed shape");
    m_[i] = beta1_ * m_[i] + (S(1) - beta1_) * grad;
    v_[i] = beta2_ * v_[i] + (S(1) - beta2_) * grad.cwiseAbs2();
    // The square root is std::sqrt, element by element, not Eigen's .sqrt(): for float
    // packets under EIGEN_FAST_MATH (on by default) that is RSQRTPS and one Newton step, and
    // the ISA leaves RSQRTPS's low bits to the CPU (Intel and AMD parts give other bits), so
    // the weights, and every flight the learner flies with them, came to depend on the CPU.
    // std::sqrt is correctly rounded (IEEE 754) on every CPU; the compiler may still use
    // SQRTPS, which is exact too. docs/training.md, "Across machines".
    const auto exact_sqrt = [](S x) { return std::sqrt(x); };
    value.array() -= lr_ * (m_[i].array() / c1) / ((v_[i].array() / c2).unaryExpr(exact_sqrt) + eps_);
  }
}

template class BasicAdam<float>;
template class BasicAdam<double>;

}  // namespace cfn::learn
