#include "host_sim/learn/perception_network.hpp"

#include "host_sim/learn/model_file.hpp"

namespace cfn::learn {

std::vector<spec::Layer> PerceptionNetwork::trunk() const {
  return {arch_.layers.begin(), arch_.layers.begin() + static_cast<std::ptrdiff_t>(arch_.trunk_layers)};
}

std::vector<spec::Layer> PerceptionNetwork::head() const {
  return {arch_.layers.begin() + static_cast<std::ptrdiff_t>(arch_.trunk_layers), arch_.layers.end()};
}

PerceptionNetwork PerceptionNetwork::make(const PerceptionArchitecture& arch, uint64_t seed) {
  PerceptionNetwork n(arch);
  if (arch.trunk_layers == 0) n.chain_.emplace(arch.network_name, arch.layers, seed);
  else n.joined_.emplace(n.trunk(), n.head(), seed, arch.network_name);
  return n;
}

PerceptionNetwork PerceptionNetwork::load(const std::filesystem::path& file, const PerceptionArchitecture& arch) {
  PerceptionNetwork n(arch);
  if (arch.trunk_layers == 0) n.chain_.emplace(load_model(file, arch.layers, arch.network_name));
  else n.joined_.emplace(load_end2end(file, n.trunk(), n.head(), arch.network_name));
  return n;
}

PerceptionNetwork PerceptionNetwork::from_weights(const NetworkWeights& weights, const PerceptionArchitecture& arch) {
  PerceptionNetwork n(arch);
  if (arch.trunk_layers == 0) n.chain_.emplace(Model::from_weights(weights, arch.layers));
  else n.joined_.emplace(End2EndModel::from_weights(weights, n.trunk(), n.head()));
  return n;
}

Model::Matrix PerceptionNetwork::forward(const Model::Matrix& batch, bool training) {
  return chain_ ? chain_->forward(batch, training) : joined_->forward(batch, training);
}

TrainReport PerceptionNetwork::train(const Dataset& train, const Dataset& val, const TrainOptions& options,
                                     const ProgressCallback& progress) {
  return chain_ ? train_regression(*chain_, train, val, options, progress)
                : train_regression(*joined_, train, val, options, progress);
}

NetworkWeights PerceptionNetwork::weights() const { return chain_ ? chain_->weights() : joined_->weights(); }

void PerceptionNetwork::save(const std::filesystem::path& file) const {
  if (chain_) save_model(*chain_, file);
  else save_model(*joined_, file);
}

void PerceptionNetwork::set_dropout_rate(double p) {
  if (chain_) chain_->set_dropout_rate(p);
  else joined_->set_dropout_rate(p);
}

int PerceptionNetwork::input_size() const { return chain_ ? chain_->input_size() : joined_->input_size(); }
int PerceptionNetwork::output_size() const { return chain_ ? chain_->output_size() : joined_->output_size(); }

}  // namespace cfn::learn
