#include "host_sim/learn/model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

namespace cfn::learn {

// ---------------------------------------------------------------------------------------------
// Rng

uint64_t Rng::next() {
  state_ += 0x9E3779B97F4A7C15ULL;
  uint64_t z = state_;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double Rng::uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }

double Rng::normal() {
  // Box-Muller; 1 - u keeps the logarithm finite.
  const double u1 = 1.0 - uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

uint64_t Rng::below(uint64_t n) {
  // Rejection keeps the result unbiased for any n.
  const uint64_t limit = ~uint64_t{0} - (~uint64_t{0} % n);
  uint64_t x = next();
  while (x >= limit) x = next();
  return x % n;
}

// ---------------------------------------------------------------------------------------------
// Shapes

bool same_shape(const spec::Layer& a, const spec::Layer& b) {
  return a.op == b.op && a.in_h == b.in_h && a.in_w == b.in_w && a.in_c == b.in_c &&
         a.out_c == b.out_c && a.kernel == b.kernel && a.stride == b.stride && a.pad == b.pad &&
         a.relu == b.relu && a.dropout_after == b.dropout_after;
}

LayerWeights layer_weights_shape(const spec::Layer& l) {
  LayerWeights lw;
  lw.kind = l.op == spec::Op::Conv2d ? LayerKind::Conv2d : LayerKind::Dense;
  lw.in_h = l.in_h;
  lw.in_w = l.in_w;
  lw.in_c = l.in_c;
  lw.out_c = l.out_c;
  lw.kernel = l.kernel;
  lw.stride = l.stride;
  lw.pad = l.pad;
  lw.relu = l.relu;
  return lw;
}

namespace {

std::string where(const std::string& name, std::size_t i) {
  return "network '" + name + "' layer " + std::to_string(i) + ": ";
}

spec::Layer layer_from(const LayerWeights& lw) {
  spec::Layer l{};
  l.op = lw.kind == LayerKind::Conv2d ? spec::Op::Conv2d : spec::Op::Dense;
  l.in_h = lw.in_h;
  l.in_w = lw.in_w;
  l.in_c = lw.in_c;
  l.out_c = lw.out_c;
  l.kernel = lw.kernel;
  l.stride = lw.stride;
  l.pad = lw.pad;
  l.relu = lw.relu;
  l.dropout_after = false;
  return l;
}

}  // namespace

template <typename S>
void BasicModel<S>::validate(const std::string& name, const std::vector<spec::Layer>& layers) {
  if (layers.empty()) throw ShapeError("network '" + name + "': no layers");
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const spec::Layer& l = layers[i];
    const std::string at = where(name, i);
    if (l.in_h <= 0 || l.in_w <= 0 || l.in_c <= 0) throw ShapeError(at + "input size in_h/in_w/in_c must be positive");
    if (l.out_c <= 0) throw ShapeError(at + "out_c must be positive");
    if (l.op == spec::Op::Conv2d) {
      if (l.kernel <= 0) throw ShapeError(at + "kernel must be positive");
      if (l.stride <= 0) throw ShapeError(at + "stride must be positive");
      if (l.pad < 0 || l.pad >= l.kernel) throw ShapeError(at + "pad must be in [0, kernel)");
      if (l.out_h() <= 0 || l.out_w() <= 0) throw ShapeError(at + "kernel larger than the padded input");
    } else {
      if (l.in_h != 1 || l.in_w != 1) throw ShapeError(at + "dense layer needs in_h = in_w = 1");
      if (l.kernel != 1 || l.stride != 1 || l.pad != 0)
        throw ShapeError(at + "dense layer needs kernel = stride = 1, pad = 0");
    }
    if (i > 0 && l.in_size() != layers[i - 1].out_size())
      throw ShapeError(at + "in_size " + std::to_string(l.in_size()) + " != out_size " +
                       std::to_string(layers[i - 1].out_size()) + " of the layer before");
  }
}

void pin_gemm_blocking() { Eigen::setCpuCacheSizes(kGemmL1Bytes, kGemmL2Bytes, kGemmL3Bytes); }

// ---------------------------------------------------------------------------------------------
// Model

template <typename S>
BasicModel<S>::BasicModel(std::string name, const std::vector<spec::Layer>& layers, uint64_t seed)
    : name_(std::move(name)), spec_(layers), dropout_rng_(seed ^ 0xD1B54A32D192ED03ULL) {
  validate(name_, spec_);
  Rng init(seed);
  stages_.resize(spec_.size());
  for (std::size_t i = 0; i < spec_.size(); ++i) {
    Stage& st = stages_[i];
    st.shape = spec_[i];
    const int fan_in = st.shape.kernel * st.shape.kernel * st.shape.in_c;
    const double std_dev = std::sqrt(2.0 / fan_in);
    st.weight.resize(st.shape.out_c, fan_in);
    // Fill in OHWI order so the draw sequence is tied to the documented layout.
    for (int o = 0; o < st.shape.out_c; ++o)
      for (int k = 0; k < fan_in; ++k) st.weight(o, k) = static_cast<S>(init.normal() * std_dev);
    st.bias = Matrix::Zero(st.shape.out_c, 1);
    st.weight_grad = Matrix::Zero(st.weight.rows(), st.weight.cols());
    st.bias_grad = Matrix::Zero(st.bias.rows(), 1);
  }
}

template <typename S>
int BasicModel<S>::input_size() const {
  return spec_.empty() ? 0 : spec_.front().in_size();
}
template <typename S>
int BasicModel<S>::output_size() const {
  return spec_.empty() ? 0 : spec_.back().out_size();
}

template <typename S>
typename BasicModel<S>::Matrix BasicModel<S>::forward(const Matrix& batch, bool training) {
  if (batch.cols() != input_size())
    throw ShapeError("network '" + name_ + "' forward: batch has " + std::to_string(batch.cols()) +
                     " columns, the network takes " + std::to_string(input_size()));
  return forward_features(batch.transpose(), training).transpose();
}

template <typename S>
typename BasicModel<S>::Matrix BasicModel<S>::backward(const Matrix& grad_out, bool need_input_grad) {
  Matrix g = backward_features(grad_out.transpose(), need_input_grad);
  return need_input_grad ? Matrix(g.transpose()) : Matrix();
}

template <typename S>
typename BasicModel<S>::Matrix BasicModel<S>::forward_features(const Matrix& x, bool training) {
  if (spec_.empty()) throw ShapeError("forward on an empty network");
  if (x.rows() != input_size())
    throw ShapeError("network '" + name_ + "' forward: input has " + std::to_string(x.rows()) +
                     " features, the network takes " + std::to_string(input_size()));
  pin_gemm_blocking();  // before the first product of a training or an inference
  Matrix a = x;
  for (Stage& st : stages_) a = stage_forward(st, a, training);
  have_training_forward_ = training;
  return a;
}

template <typename S>
typename BasicModel<S>::Matrix BasicModel<S>::backward_features(const Matrix& grad, bool need_input_grad) {
  if (!have_training_forward_)
    throw ShapeError("network '" + name_ + "' backward: no forward(training = true) before it");
  const Stage& last = stages_.back();
  if (grad.rows() != output_size() || grad.cols() != last.output_cache.cols())
    throw ShapeError("network '" + name_ + "' backward: gradient is " + std::to_string(grad.cols()) + " x " +
                     std::to_string(grad.rows()) + ", the last output was " +
                     std::to_string(last.output_cache.cols()) + " x " + std::to_string(output_size()));
  Matrix g = grad;
  for (std::size_t i = stages_.size(); i-- > 0;)
    g = stage_backward(stages_[i], std::move(g), need_input_grad || i > 0);
  return g;
}

template <typename S>
typename BasicModel<S>::Matrix BasicModel<S>::stage_forward(Stage& st, const Matrix& x, bool training) {
  const spec::Layer& l = st.shape;
  const Eigen::Index n = x.cols();
  Matrix y;
  if (l.op == spec::Op::Conv2d) {
    // im2col: one column per output position (sample-major, then row, then column), rows in
    // the (ky, kx, c) order of an OHWI weight row. W * columns then yields out_c x positions,
    // which in memory is each sample's HWC output tensor, contiguous.
    const int k = l.kernel, c = l.in_c, oh = l.out_h(), ow = l.out_w();
    const int patch = k * k * c;
    st.input_cache.resize(patch, static_cast<Eigen::Index>(oh) * ow * n);
    for (Eigen::Index s = 0; s < n; ++s) {
      const S* src = x.col(s).data();
      for (int oy = 0; oy < oh; ++oy)
        for (int ox = 0; ox < ow; ++ox) {
          S* dst = st.input_cache.col((s * oh + oy) * ow + ox).data();
          for (int ky = 0; ky < k; ++ky) {
            const int iy = oy * l.stride - l.pad + ky;
            for (int kx = 0; kx < k; ++kx) {
              const int ix = ox * l.stride - l.pad + kx;
              S* d = dst + (ky * k + kx) * c;
              if (iy < 0 || iy >= l.in_h || ix < 0 || ix >= l.in_w)
                std::fill(d, d + c, S(0));
              else
                std::memcpy(d, src + (static_cast<std::ptrdiff_t>(iy) * l.in_w + ix) * c, sizeof(S) * c);
            }
          }
        }
    }
    Matrix out = st.weight * st.input_cache;
    out.colwise() += st.bias.col(0);
    y = Eigen::Map<Matrix>(out.data(), l.out_size(), n);
  } else {
    st.input_cache = x;
    y = st.weight * x;
    y.colwise() += st.bias.col(0);
  }
  if (l.relu) y = y.cwiseMax(S(0));
  if (training) st.output_cache = y;
  if (training && l.dropout_after) {
    st.dropout_mask.resize(y.rows(), y.cols());
    S* m = st.dropout_mask.data();
    const Eigen::Index total = st.dropout_mask.size();
    if (dropout_rate_ == 0.5) {
      // Inverted dropout, p = 0.5: one random bit per activation, kept values doubled.
      for (Eigen::Index i = 0; i < total; i += 64) {
        uint64_t bits = dropout_rng_.next();
        const Eigen::Index end = std::min<Eigen::Index>(total, i + 64);
        for (Eigen::Index j = i; j < end; ++j, bits >>= 1) m[j] = (bits & 1U) ? S(2) : S(0);
      }
    } else {
      // Any other rate p: one uniform per activation, kept values scaled by 1 / (1 - p).
      const S keep_scale = S(1.0 / (1.0 - dropout_rate_));
      for (Eigen::Index j = 0; j < total; ++j) m[j] = dropout_rng_.uniform() < dropout_rate_ ? S(0) : keep_scale;
    }
    y = y.cwiseProduct(st.dropout_mask);
  } else if (training) {
    st.dropout_mask.resize(0, 0);
  }
  return y;
}

template <typename S>
typename BasicModel<S>::Matrix BasicModel<S>::stage_backward(Stage& st, Matrix grad, bool need_input_grad) {
  const spec::Layer& l = st.shape;
  if (st.dropout_mask.size() != 0) grad = grad.cwiseProduct(st.dropout_mask);
  if (l.relu) grad = (st.output_cache.array() > S(0)).select(grad, S(0));
  const Eigen::Index n = grad.cols();
  if (l.op == spec::Op::Conv2d) {
    const int k = l.kernel, c = l.in_c, oh = l.out_h(), ow = l.out_w();
    Eigen::Map<const Matrix> g(grad.data(), l.out_c, static_cast<Eigen::Index>(oh) * ow * n);
    st.weight_grad.noalias() += g * st.input_cache.transpose();
    st.bias_grad.col(0) += g.rowwise().sum();
    if (!need_input_grad) return Matrix();
    Matrix dcols = st.weight.transpose() * g;
    // col2im: scatter each patch gradient back onto the input positions it was read from.
    Matrix dx = Matrix::Zero(l.in_size(), n);
    for (Eigen::Index s = 0; s < n; ++s) {
      S* dst = dx.col(s).data();
      for (int oy = 0; oy < oh; ++oy)
        for (int ox = 0; ox < ow; ++ox) {
          const S* src = dcols.col((s * oh + oy) * ow + ox).data();
          for (int ky = 0; ky < k; ++ky) {
            const int iy = oy * l.stride - l.pad + ky;
            if (iy < 0 || iy >= l.in_h) continue;
            for (int kx = 0; kx < k; ++kx) {
              const int ix = ox * l.stride - l.pad + kx;
              if (ix < 0 || ix >= l.in_w) continue;
              S* d = dst + (static_cast<std::ptrdiff_t>(iy) * l.in_w + ix) * c;
              const S* p = src + (ky * k + kx) * c;
              for (int ch = 0; ch < c; ++ch) d[ch] += p[ch];
            }
          }
        }
    }
    return dx;
  }
  st.weight_grad.noalias() += grad * st.input_cache.transpose();
  st.bias_grad.col(0) += grad.rowwise().sum();
  if (!need_input_grad) return Matrix();
  return st.weight.transpose() * grad;
}

template <typename S>
void BasicModel<S>::set_dropout_rate(double p) {
  if (!(p >= 0.0 && p < 1.0)) throw std::invalid_argument("dropout rate must be in [0, 1)");
  dropout_rate_ = p;
}

template <typename S>
void BasicModel<S>::zero_grad() {
  for (Stage& st : stages_) {
    st.weight_grad.setZero();
    st.bias_grad.setZero();
  }
}

template <typename S>
std::vector<BasicParam<S>> BasicModel<S>::params() {
  std::vector<BasicParam<S>> out;
  for (std::size_t i = 0; i < stages_.size(); ++i) {
    const std::string base = "layer" + std::to_string(i);
    out.push_back({base + ".weight", &stages_[i].weight, &stages_[i].weight_grad});
    out.push_back({base + ".bias", &stages_[i].bias, &stages_[i].bias_grad});
  }
  return out;
}

template <typename S>
NetworkWeights BasicModel<S>::weights() const {
  NetworkWeights nw;
  nw.name = name_;
  for (const Stage& st : stages_) {
    const spec::Layer& l = st.shape;
    LayerWeights lw = layer_weights_shape(l);
    // Row o of `weight` is already in OHWI ([ky][kx][c]) or [in] order.
    lw.weights.resize(static_cast<std::size_t>(st.weight.size()));
    for (Eigen::Index o = 0; o < st.weight.rows(); ++o)
      for (Eigen::Index k = 0; k < st.weight.cols(); ++k)
        lw.weights[static_cast<std::size_t>(o * st.weight.cols() + k)] = static_cast<float>(st.weight(o, k));
    lw.bias.resize(static_cast<std::size_t>(st.bias.rows()));
    for (Eigen::Index o = 0; o < st.bias.rows(); ++o) lw.bias[static_cast<std::size_t>(o)] = static_cast<float>(st.bias(o, 0));
    nw.layers.push_back(std::move(lw));
  }
  return nw;
}

template <typename S>
BasicModel<S> BasicModel<S>::from_weights(const NetworkWeights& nw) {
  std::vector<spec::Layer> layers;
  for (const LayerWeights& lw : nw.layers) layers.push_back(layer_from(lw));
  return from_weights(nw, layers);
}

template <typename S>
BasicModel<S> BasicModel<S>::from_weights(const NetworkWeights& nw, const std::vector<spec::Layer>& spec) {
  if (nw.layers.size() != spec.size())
    throw ShapeError("network '" + nw.name + "': " + std::to_string(nw.layers.size()) + " layers, spec has " +
                     std::to_string(spec.size()));
  for (std::size_t i = 0; i < spec.size(); ++i) {
    spec::Layer got = layer_from(nw.layers[i]);
    got.dropout_after = spec[i].dropout_after;  // not carried by NetworkWeights
    if (!same_shape(got, spec[i])) throw ShapeError(where(nw.name, i) + "shape differs from the spec");
  }
  validate(nw.name, spec);
  BasicModel m;
  m.name_ = nw.name;
  m.spec_ = spec;
  m.stages_.resize(spec.size());
  for (std::size_t i = 0; i < spec.size(); ++i) {
    Stage& st = m.stages_[i];
    const LayerWeights& lw = nw.layers[i];
    st.shape = spec[i];
    const int fan_in = st.shape.kernel * st.shape.kernel * st.shape.in_c;
    if (lw.weights.size() != static_cast<std::size_t>(st.shape.out_c) * static_cast<std::size_t>(fan_in))
      throw ShapeError(where(nw.name, i) + "weights has " + std::to_string(lw.weights.size()) + " values, expected " +
                       std::to_string(st.shape.out_c * fan_in));
    if (lw.bias.size() != static_cast<std::size_t>(st.shape.out_c))
      throw ShapeError(where(nw.name, i) + "bias has " + std::to_string(lw.bias.size()) + " values, expected " +
                       std::to_string(st.shape.out_c));
    st.weight.resize(st.shape.out_c, fan_in);
    for (int o = 0; o < st.shape.out_c; ++o)
      for (int k = 0; k < fan_in; ++k) st.weight(o, k) = static_cast<S>(lw.weights[static_cast<std::size_t>(o) * fan_in + k]);
    st.bias.resize(st.shape.out_c, 1);
    for (int o = 0; o < st.shape.out_c; ++o) st.bias(o, 0) = static_cast<S>(lw.bias[static_cast<std::size_t>(o)]);
    st.weight_grad = Matrix::Zero(st.weight.rows(), st.weight.cols());
    st.bias_grad = Matrix::Zero(st.bias.rows(), 1);
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// End2End

template <typename S>
BasicEnd2EndModel<S>::BasicEnd2EndModel(const std::vector<spec::Layer>& trunk,
                                        const std::vector<spec::Layer>& head, uint64_t seed, std::string name)
    : name_(std::move(name)), trunk_("end2end.trunk", trunk, seed), head_("end2end.head", head, seed ^ 0xA0761D6478BD642FULL) {
  state_size_ = head.front().in_size() - trunk.back().out_size();
  if (state_size_ <= 0)
    throw ShapeError("network 'end2end': head layer 0 in_size " + std::to_string(head.front().in_size()) +
                     " must exceed the trunk output " + std::to_string(trunk.back().out_size()));
}

template <typename S>
typename BasicEnd2EndModel<S>::Matrix BasicEnd2EndModel<S>::forward(const Matrix& joined, bool training) {
  if (joined.cols() != input_size())
    throw ShapeError("network 'end2end' forward: batch has " + std::to_string(joined.cols()) +
                     " columns, expected frame " + std::to_string(frame_size()) + " + state " +
                     std::to_string(state_size_));
  return forward(joined.leftCols(frame_size()), joined.rightCols(state_size_), training);
}

template <typename S>
typename BasicEnd2EndModel<S>::Matrix BasicEnd2EndModel<S>::forward(const Matrix& frames, const Matrix& state,
                                                                   bool training) {
  if (frames.cols() != frame_size() || state.cols() != state_size_ || frames.rows() != state.rows())
    throw ShapeError("network 'end2end' forward: frames " + std::to_string(frames.rows()) + " x " +
                     std::to_string(frames.cols()) + " and state " + std::to_string(state.rows()) + " x " +
                     std::to_string(state.cols()) + " do not fit frame " + std::to_string(frame_size()) +
                     " / state " + std::to_string(state_size_));
  const Matrix features = trunk_.forward_features(frames.transpose(), training);
  Matrix joined(features.rows() + state_size_, features.cols());
  joined.topRows(features.rows()) = features;
  joined.bottomRows(state_size_) = state.transpose();
  return head_.forward_features(joined, training).transpose();
}

template <typename S>
typename BasicEnd2EndModel<S>::Matrix BasicEnd2EndModel<S>::backward(const Matrix& grad_out, bool need_input_grad) {
  const Matrix g_joined = head_.backward_features(grad_out.transpose(), true);
  const Eigen::Index trunk_out = g_joined.rows() - state_size_;
  Matrix out = Matrix::Zero(g_joined.cols(), input_size());
  out.rightCols(state_size_) = g_joined.bottomRows(state_size_).transpose();
  Matrix g_frames = trunk_.backward_features(g_joined.topRows(trunk_out), need_input_grad);
  if (need_input_grad) out.leftCols(frame_size()) = g_frames.transpose();
  return out;
}

template <typename S>
void BasicEnd2EndModel<S>::zero_grad() {
  trunk_.zero_grad();
  head_.zero_grad();
}

template <typename S>
std::vector<BasicParam<S>> BasicEnd2EndModel<S>::params() {
  std::vector<BasicParam<S>> out = trunk_.params();
  for (BasicParam<S>& p : out) p.name = "trunk." + p.name;
  for (BasicParam<S>& p : head_.params()) out.push_back({"head." + p.name, p.value, p.grad});
  return out;
}

template <typename S>
NetworkWeights BasicEnd2EndModel<S>::weights() const {
  NetworkWeights nw = trunk_.weights();
  nw.name = name_;
  for (LayerWeights& lw : head_.weights().layers) nw.layers.push_back(std::move(lw));
  return nw;
}

template <typename S>
BasicEnd2EndModel<S> BasicEnd2EndModel<S>::from_weights(const NetworkWeights& nw,
                                                        const std::vector<spec::Layer>& trunk,
                                                        const std::vector<spec::Layer>& head) {
  if (nw.layers.size() != trunk.size() + head.size())
    throw ShapeError("network '" + nw.name + "': " + std::to_string(nw.layers.size()) + " layers, spec has " +
                     std::to_string(trunk.size() + head.size()));
  BasicEnd2EndModel m(trunk, head, 0);  // validates the two specs and the state size
  NetworkWeights part_trunk{"end2end.trunk", {nw.layers.begin(), nw.layers.begin() + static_cast<std::ptrdiff_t>(trunk.size())}};
  NetworkWeights part_head{"end2end.head", {nw.layers.begin() + static_cast<std::ptrdiff_t>(trunk.size()), nw.layers.end()}};
  m.trunk_ = BasicModel<S>::from_weights(part_trunk, trunk);
  m.head_ = BasicModel<S>::from_weights(part_head, head);
  m.name_ = nw.name;
  return m;
}

template <typename S>
void BasicEnd2EndModel<S>::set_dropout_seed(uint64_t seed) {
  trunk_.set_dropout_seed(seed);
  head_.set_dropout_seed(seed ^ 0xE7037ED1A0B428DBULL);
}

template class BasicModel<float>;
template class BasicModel<double>;
template class BasicEnd2EndModel<float>;
template class BasicEnd2EndModel<double>;

}  // namespace cfn::learn
