// A plain-loop float forward pass over learn::NetworkWeights: the float side of calibration
// and of the float-vs-int8 comparison. Written here on purpose (not host_sim/learn's Eigen
// model) so that the exporter depends only on the hand-off struct.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "host_sim/learn/network_weights.hpp"
#include "shared/nn/network_spec.hpp"

namespace cfn::exporter {

// Bad model or input: names the network, the layer and the field that is wrong.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The spec layer a LayerWeights describes (shape fields only; dropout is training-only).
spec::Layer to_spec(const learn::LayerWeights& l);

// Throws ModelError unless the layer sizes (weights, bias, chaining) are consistent.
void validate(const learn::NetworkWeights& net);

// Throws ModelError naming the first layer and field that differs from the spec.
template <std::size_t N>
void check_against_spec(const learn::NetworkWeights& net, const std::array<spec::Layer, N>& layers);

// Output of every layer (after its fused ReLU), in execution order; input is HWC, float
// (perception: pixel / 255; CFN: waypoints in m, roll/pitch in rad, velocity in m/s).
std::vector<std::vector<float>> forward_all(const learn::NetworkWeights& net, const std::vector<float>& input);

// The network output only.
std::vector<float> forward(const learn::NetworkWeights& net, const std::vector<float>& input);

template <std::size_t N>
void check_against_spec(const learn::NetworkWeights& net, const std::array<spec::Layer, N>& layers) {
  validate(net);
  const std::string where = "network '" + net.name + "'";
  if (net.layers.size() != N) {
    throw ModelError(where + ": field 'layers' has " + std::to_string(net.layers.size()) +
                     " layers, the spec has " + std::to_string(N));
  }
  for (std::size_t i = 0; i < N; ++i) {
    const spec::Layer a = to_spec(net.layers[i]);
    const spec::Layer& b = layers[i];
    const std::string at = where + " layer " + std::to_string(i) + ": field '";
    auto check = [&](const char* field, long long got, long long want) {
      if (got != want) {
        throw ModelError(at + field + "' is " + std::to_string(got) + ", the spec says " + std::to_string(want));
      }
    };
    check("kind", static_cast<int>(a.op), static_cast<int>(b.op));
    check("in_h", a.in_h, b.in_h);
    check("in_w", a.in_w, b.in_w);
    check("in_c", a.in_c, b.in_c);
    check("out_c", a.out_c, b.out_c);
    check("kernel", a.kernel, b.kernel);
    check("stride", a.stride, b.stride);
    check("pad", a.pad, b.pad);
    check("relu", a.relu, b.relu);
  }
}

}  // namespace cfn::exporter
