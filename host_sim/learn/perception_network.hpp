#pragma once

// A float perception network of any architecture the trainer knows (perception_architectures.hpp):
// one chain of layers (the spec's, wide-trunk) as a Model, or a trunk whose output is joined to
// side inputs before the head (attitude) as an End2EndModel. The tools that train, measure,
// debias and fly a perception network on the host take this, so each architecture is one name
// to them. A sample's input is the architecture's input_size() values: the frame, then its side
// inputs.

#include <filesystem>
#include <optional>

#include "host_sim/learn/dataset.hpp"
#include "host_sim/learn/model.hpp"
#include "host_sim/learn/perception_architectures.hpp"
#include "host_sim/learn/trainer.hpp"

namespace cfn::learn {

class PerceptionNetwork {
 public:
  // He-initialised from `seed` (Model / End2EndModel's own initialisation).
  static PerceptionNetwork make(const PerceptionArchitecture& arch, uint64_t seed);
  // A model file of this architecture (its network name and shapes), ModelFileError otherwise.
  static PerceptionNetwork load(const std::filesystem::path& file, const PerceptionArchitecture& arch);
  // The weights in the hand-off layout (all layers in order), e.g. after editing them.
  static PerceptionNetwork from_weights(const NetworkWeights& weights, const PerceptionArchitecture& arch);

  // batch: rows = samples, cols = input_size().
  Model::Matrix forward(const Model::Matrix& batch, bool training);
  TrainReport train(const Dataset& train, const Dataset& val, const TrainOptions& options,
                    const ProgressCallback& progress = {});
  NetworkWeights weights() const;
  void save(const std::filesystem::path& file) const;
  void set_dropout_rate(double p);

  int input_size() const;
  int output_size() const;
  const PerceptionArchitecture& architecture() const { return arch_; }

 private:
  explicit PerceptionNetwork(PerceptionArchitecture arch) : arch_(std::move(arch)) {}
  std::vector<spec::Layer> trunk() const;
  std::vector<spec::Layer> head() const;

  PerceptionArchitecture arch_;
  std::optional<Model> chain_;       // trunk_layers == 0
  std::optional<End2EndModel> joined_;  // trunk_layers > 0
};

// The free functions the trainer's tools call on a Model, for any architecture.
inline TrainReport train_regression(PerceptionNetwork& network, const Dataset& train, const Dataset& val,
                                    const TrainOptions& options, const ProgressCallback& progress = {}) {
  return network.train(train, val, options, progress);
}
inline void save_model(const PerceptionNetwork& network, const std::filesystem::path& file) { network.save(file); }

}  // namespace cfn::learn
