// An exponential moving average of a model's parameters (Polyak averaging), kept beside the
// model being trained. Online learning takes an Adam step every control tick at a constant
// learning rate, so the last step's weights are one noisy point of where training wanders;
// the average over the last ~1 / (1 - decay) steps is the usual remedy. It only reads the
// trained model, so training itself (and every random number) is unchanged by keeping it.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>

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

}  // namespace cfn::learn
