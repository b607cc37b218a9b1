// Float networks for training on the host: convolution (im2col + Eigen GEMM), dense, ReLU and
// inverted dropout, built from the constexpr specs in shared/nn/network_spec.hpp.
//
// Units and layout:
//  - A batch is a matrix with one row per sample and one column per input feature; an image
//    sample is its HWC tensor flattened (channel fastest), the same order the firmware uses.
//    Values are taken as given (the caller picks the pixel scale, e.g. gray / 255).
//  - Conv weights are OHWI [out_c][kernel][kernel][in_c]; dense weights are [out][in]; biases
//    [out]. weights() / from_weights() use exactly this layout (see network_weights.hpp).
//  - Every layer is: linear (conv or dense) -> ReLU if spec.relu -> dropout 0.5 if
//    spec.dropout_after and training. Dropout is inverted (kept values scaled by 2), so
//    inference needs no rescaling.
//
// The classes are templates on the scalar so the gradient checks can run the very same code in
// double; training uses the float aliases Model and End2EndModel. Everything is deterministic
// from a seed: SplitMix64 random numbers (not std:: distributions, whose output differs between
// standard libraries) and single-threaded Eigen.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "host_sim/learn/network_weights.hpp"
#include "shared/nn/network_spec.hpp"

namespace cfn::learn {

// Eigen blocks a matrix product's depth by the L1 data cache it reads off the CPU, and the
// float sums round block by block, so the same training gave other weights on a CPU whose L1 is
// 48 KiB than with 32 KiB (docs/training.md, "Across machines"). Every forward pass pins the
// sizes Eigen blocks for to these, so weights depend on the code, the data and the seed, not on
// the CPU's caches. L2 and L3 only split rows and columns, which changes no sum; they are pinned
// as well so every product is blocked alike.
inline constexpr std::ptrdiff_t kGemmL1Bytes = 48 * 1024;
inline constexpr std::ptrdiff_t kGemmL2Bytes = 1024 * 1024;
inline constexpr std::ptrdiff_t kGemmL3Bytes = 2 * 1024 * 1024;
void pin_gemm_blocking();

template <typename S>
using MatrixT = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using VectorT = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// A network spec, a batch or a weight set whose shape is wrong; the message names the layer
// and the field.
class ShapeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Portable deterministic random numbers (SplitMix64).
class Rng {
 public:
  explicit Rng(uint64_t seed = 0) : state_(seed) {}
  uint64_t next();
  double uniform();        // [0, 1) from 53 bits
  double normal();         // standard normal, Box-Muller
  uint64_t below(uint64_t n);  // uniform in [0, n), unbiased; n > 0

 private:
  uint64_t state_;
};

// A trainable tensor and its gradient (same shape); pointers into the owning model, valid
// until the model is moved or destroyed.
template <typename S>
struct BasicParam {
  std::string name;  // e.g. "layer2.weight"
  MatrixT<S>* value;
  MatrixT<S>* grad;
};

template <typename S>
class BasicModel {
 public:
  using Matrix = MatrixT<S>;

  BasicModel() = default;
  // He-normal weights (std sqrt(2 / fan_in)), zero biases. Throws ShapeError if consecutive
  // layers do not chain (in_size of a layer != out_size of the one before) or a field is out of
  // range.
  BasicModel(std::string name, const std::vector<spec::Layer>& layers, uint64_t seed);

  // batch: rows = samples, cols = input_size(). Returns rows = samples, cols = output_size().
  // training = true applies dropout (a fresh mask per call) and keeps what backward() needs.
  Matrix forward(const Matrix& batch, bool training);
  // grad_out: d loss / d output of the last forward(training = true), same shape as it.
  // Adds the parameter gradients to grad (call zero_grad() between steps) and returns
  // d loss / d input (rows = samples), or an empty matrix if need_input_grad is false.
  Matrix backward(const Matrix& grad_out, bool need_input_grad = true);
  void zero_grad();
  std::vector<BasicParam<S>> params();

  // The float hand-off (OHWI / [out][in]); dropout flags are not part of it.
  NetworkWeights weights() const;
  // Inverse of weights(); dropout flags are off (an inference model). Throws ShapeError if a
  // weight or bias vector has the wrong length or the layers do not chain.
  static BasicModel from_weights(const NetworkWeights& weights);
  // As above, but the layer shapes must equal `spec` (ShapeError otherwise) and the dropout
  // flags are taken from it, so the model can be trained further.
  static BasicModel from_weights(const NetworkWeights& weights, const std::vector<spec::Layer>& spec);

  // The dropout rate p of the layers with dropout_after, in [0, 1) (std::invalid_argument
  // otherwise); default 0.5, the spec's. p = 0 keeps every activation.
  void set_dropout_rate(double p);
  double dropout_rate() const { return dropout_rate_; }
  // Reseeds the dropout mask generator (training reproducible regardless of history).
  void set_dropout_seed(uint64_t seed) { dropout_rng_ = Rng(seed); }

  const std::string& name() const { return name_; }
  const std::vector<spec::Layer>& layers() const { return spec_; }
  int input_size() const;
  int output_size() const;

  // Internal layout: features x samples (a sample is a contiguous column). Used by
  // End2EndModel to avoid transposing twice.
  Matrix forward_features(const Matrix& x, bool training);
  Matrix backward_features(const Matrix& grad, bool need_input_grad);

 private:
  struct Stage {
    spec::Layer shape{};
    Matrix weight;  // [out_c] x [kernel * kernel * in_c] (row = OHWI order)
    Matrix bias;    // [out_c] x 1
    Matrix weight_grad, bias_grad;
    Matrix input_cache;   // conv: im2col patches; dense: the input (features x samples)
    Matrix output_cache;  // after ReLU, before dropout
    Matrix dropout_mask;  // 0 or 2 where dropout ran, empty otherwise
  };
  static void validate(const std::string& name, const std::vector<spec::Layer>& layers);
  Matrix stage_forward(Stage& st, const Matrix& x, bool training);
  Matrix stage_backward(Stage& st, Matrix grad, bool need_input_grad);

  std::string name_;
  std::vector<spec::Layer> spec_;
  std::vector<Stage> stages_;
  Rng dropout_rng_{0};
  double dropout_rate_ = 0.5;
  bool have_training_forward_ = false;
};

// The End2End baseline: a convolutional trunk, the vehicle state appended to its flattened
// HWC output, then a dense head. Its input is one row per sample: [frame HWC | state].
template <typename S>
class BasicEnd2EndModel {
 public:
  using Matrix = MatrixT<S>;

  BasicEnd2EndModel() = default;
  // head.front().in_size() must exceed trunk.back().out_size(); the difference is the number
  // of state values (ShapeError otherwise).
  BasicEnd2EndModel(const std::vector<spec::Layer>& trunk, const std::vector<spec::Layer>& head,
                    uint64_t seed, std::string name = "end2end");

  Matrix forward(const Matrix& joined, bool training);  // cols = frame_size() + state_size()
  Matrix forward(const Matrix& frames, const Matrix& state, bool training);
  // Returns d loss / d [frame | state] (the frame part is zero if need_input_grad is false).
  Matrix backward(const Matrix& grad_out, bool need_input_grad = true);
  void zero_grad();
  std::vector<BasicParam<S>> params();

  // The name (default "end2end"), the trunk's layers then the head's; the first head layer reads
  // [trunk output HWC flattened | state].
  NetworkWeights weights() const;
  static BasicEnd2EndModel from_weights(const NetworkWeights& weights,
                                        const std::vector<spec::Layer>& trunk,
                                        const std::vector<spec::Layer>& head);
  void set_dropout_seed(uint64_t seed);
  // The trunk's and the head's dropout rate (BasicModel::set_dropout_rate).
  void set_dropout_rate(double p) {
    trunk_.set_dropout_rate(p);
    head_.set_dropout_rate(p);
  }

  int frame_size() const { return trunk_.input_size(); }
  int state_size() const { return state_size_; }
  int input_size() const { return frame_size() + state_size_; }
  int output_size() const { return head_.output_size(); }
  const std::string& name() const { return name_; }
  BasicModel<S>& trunk() { return trunk_; }
  BasicModel<S>& head() { return head_; }
  const BasicModel<S>& trunk() const { return trunk_; }
  const BasicModel<S>& head() const { return head_; }

 private:
  std::string name_ = "end2end";
  BasicModel<S> trunk_, head_;
  int state_size_ = 0;
};

using Model = BasicModel<float>;
using End2EndModel = BasicEnd2EndModel<float>;
using Param = BasicParam<float>;

template <typename S = float, std::size_t N>
BasicModel<S> make_model(const std::array<spec::Layer, N>& layers, uint64_t seed,
                         std::string name = "model") {
  return BasicModel<S>(std::move(name), std::vector<spec::Layer>(layers.begin(), layers.end()), seed);
}

template <typename S = float, std::size_t T, std::size_t H>
BasicEnd2EndModel<S> make_end2end(const std::array<spec::Layer, T>& trunk,
                                  const std::array<spec::Layer, H>& head, uint64_t seed) {
  return BasicEnd2EndModel<S>(std::vector<spec::Layer>(trunk.begin(), trunk.end()),
                              std::vector<spec::Layer>(head.begin(), head.end()), seed);
}

// Field-by-field equality of two layer shapes (op, sizes, kernel, stride, pad, relu, dropout).
bool same_shape(const spec::Layer& a, const spec::Layer& b);

// A LayerWeights with the shape fields of `layer` filled in and no weights yet.
LayerWeights layer_weights_shape(const spec::Layer& layer);

extern template class BasicModel<float>;
extern template class BasicModel<double>;
extern template class BasicEnd2EndModel<float>;
extern template class BasicEnd2EndModel<double>;

}  // namespace cfn::learn
