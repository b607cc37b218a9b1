#include "firmware/platform/posix/weights_file.hpp"

#include <cstdio>
#include <vector>

namespace cfn::sil {
namespace {

std::vector<uint8_t> read_bytes(const std::string& file, std::size_t expected, const char* net) {
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) throw WeightsFileError(file + ": cannot open for reading");
  std::vector<uint8_t> data(expected + 1);
  const std::size_t n = std::fread(data.data(), 1, data.size(), f);
  const bool err = std::ferror(f) != 0;
  std::fclose(f);
  if (err) throw WeightsFileError(file + ": read error");
  if (n != expected)
    throw WeightsFileError(file + ": " + (n > expected ? "more than " + std::to_string(expected) : std::to_string(n)) +
                           " bytes, a " + net + " weights file has " + std::to_string(expected) +
                           " (wrong network or not a weights file)");
  data.resize(n);
  return data;
}

template <std::size_t N, std::size_t W, std::size_t C>
const nn::QuantizedModel<N>& load(const std::string& file, const std::array<spec::Layer, N>& layers,
                                  nn::ModelStorage<N, W, C>& storage, const char* net) {
  const std::vector<uint8_t> data = read_bytes(file, nn::blob_bytes(layers), net);
  const nn::BlobStatus s = nn::read_model_blob(layers, data.data(), data.size(), storage);
  if (s != nn::BlobStatus::Ok)
    throw WeightsFileError(file + ": not a valid " + std::string(net) + " weights file: " + nn::blob_status_name(s));
  return storage.model;
}

}  // namespace

const nn::PerceptionModel& load_weights_file(const std::string& file, nn::PerceptionStorage& storage) {
  return load(file, spec::perception::kLayers, storage, "perception");
}
const nn::CfnModel& load_weights_file(const std::string& file, nn::CfnStorage& storage) {
  return load(file, spec::cfn_net::kLayers, storage, "cfn");
}

}  // namespace cfn::sil
