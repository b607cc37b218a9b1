// An exponential moving average of a model's parameters (Polyak averaging), kept beside the
// model being trained. Online learning takes an Adam step every control tick at a constant
// learning rate, so the last step's weights are one noisy point of where training wanders;
// the average over the last ~1 / (1 - decay) steps is the usual remedy. It only reads the
// trained model, so training itself (and every random number) is unchanged by keeping it.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "host_sim/learn/model.hpp"

namespace cfn::learn {

class WeightAverage {
 public:
  // decay in (0, 1): each update keeps this share of the average and takes the rest from the
  // model. The first update copies the model (no start-up bias toward zero).
  explicit WeightAverage(double decay) : decay_(decay) {
    if (!(decay > 0.0 && decay < 1.0)) throw std::invalid_argument("weight average: decay must be in (0, 1)");
  }

  void update(Model& model) {
    ++updates_;
    if (!average_) {
      average_ = model;
      return;
    }
    const auto from = model.params();
    const auto to = average_->params();
    if (from.size() != to.size()) throw ShapeError("weight average: the model's parameter list changed");
    const float keep = static_cast<float>(decay_), take = static_cast<float>(1.0 - decay_);
    for (std::size_t i = 0; i < from.size(); ++i) {
      if (from[i].value->rows() != to[i].value->rows() || from[i].value->cols() != to[i].value->cols())
        throw ShapeError("weight average: " + from[i].name + " changed shape");
      *to[i].value = keep * *to[i].value + take * *from[i].value;
    }
  }

  long updates() const { return updates_; }
  // The averaged network (throws std::logic_error before the first update).
  NetworkWeights weights() const {
    if (!average_) throw std::logic_error("weight average: no update yet");
    return average_->weights();
  }

 private:
  double decay_;
  long updates_ = 0;
  std::optional<Model> average_;
};

// The uniform mean of several networks' weights (a "model soup", Wortsman et al. 2022): for
// networks fine-tuned from one start that differ only in their seed, the mean usually stays in
// their common basin (the premise that docs/training.md's "The four seeds' mean" tested in
// flight), and is one network where their ensemble would be several. Summed in double,
// in the order given, so the result depends only on the inputs. All networks must have the
// first one's name and layer shapes (ShapeError otherwise, naming the network and the layer).
inline NetworkWeights uniform_average(const std::vector<NetworkWeights>& networks) {
  if (networks.empty()) throw std::invalid_argument("uniform average: no network given");
  const NetworkWeights& first = networks.front();
  for (std::size_t m = 1; m < networks.size(); ++m) {
    const NetworkWeights& n = networks[m];
    const std::string which = "uniform average: network " + std::to_string(m + 1);
    if (n.name != first.name) throw ShapeError(which + " is \"" + n.name + "\", the first is \"" + first.name + "\"");
    if (n.layers.size() != first.layers.size())
      throw ShapeError(which + " has " + std::to_string(n.layers.size()) + " layers, the first has " +
                       std::to_string(first.layers.size()));
    for (std::size_t l = 0; l < n.layers.size(); ++l) {
      const LayerWeights &a = first.layers[l], &b = n.layers[l];
      if (a.kind != b.kind || a.in_h != b.in_h || a.in_w != b.in_w || a.in_c != b.in_c || a.out_c != b.out_c ||
          a.kernel != b.kernel || a.stride != b.stride || a.pad != b.pad || a.relu != b.relu ||
          a.weights.size() != b.weights.size() || a.bias.size() != b.bias.size())
        throw ShapeError(which + "'s layer " + std::to_string(l + 1) + " differs in shape from the first's");
    }
  }
  NetworkWeights mean = first;
  const double n = static_cast<double>(networks.size());
  auto average = [&](auto member, std::size_t l, std::vector<float>& out) {
    for (std::size_t k = 0; k < out.size(); ++k) {
      double sum = 0.0;
      for (const NetworkWeights& w : networks) sum += static_cast<double>((w.layers[l].*member)[k]);
      out[k] = static_cast<float>(sum / n);
    }
  };
  for (std::size_t l = 0; l < mean.layers.size(); ++l) {
    average(&LayerWeights::weights, l, mean.layers[l].weights);
    average(&LayerWeights::bias, l, mean.layers[l].bias);
  }
  return mean;
}

}  // namespace cfn::learn
