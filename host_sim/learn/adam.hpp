// Adam (Kingma & Ba 2015) with bias correction. The moment estimates are kept per parameter
// in the order params() lists them, so one Adam belongs to one model; step() checks that the
// parameter shapes still match and throws ShapeError otherwise.
#pragma once

#include <vector>

#include "host_sim/learn/model.hpp"

namespace cfn::learn {

template <typename S>
class BasicAdam {
 public:
  explicit BasicAdam(S lr, S beta1 = S(0.9), S beta2 = S(0.999), S eps = S(1e-8));
  // value -= lr * m_hat / (sqrt(v_hat) + eps), from each parameter's accumulated grad.
  void step(const std::vector<BasicParam<S>>& params);
  void step(BasicModel<S>& model) { step(model.params()); }
  void step(BasicEnd2EndModel<S>& model) { step(model.params()); }
  void set_learning_rate(S lr) { lr_ = lr; }
  S learning_rate() const { return lr_; }
  long steps() const { return t_; }

 private:
  S lr_, beta1_, beta2_, eps_;
  long t_ = 0;
  std::vector<MatrixT<S>> m_, v_;
};

using Adam = BasicAdam<float>;

extern template class BasicAdam<float>;
extern template class BasicAdam<double>;

}  // namespace cfn::learn
