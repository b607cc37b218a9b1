// Reading a run-time weights file (firmware/core/nn/model_blob.hpp) from disk into a
// ModelStorage, on a POSIX host (fc_sil, `cfn race --perception-model`). Host code: the file
// is read once; the storage is the caller's (static in fc_sil).
#pragma once

#include <stdexcept>
#include <string>

#include "firmware/core/nn/model_blob.hpp"

namespace cfn::sil {

// what(): "<file>: <problem>" (cannot open, a BlobStatus name, or the file size).
class WeightsFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Fills storage from FILE and returns storage.model; throws WeightsFileError otherwise.
const nn::PerceptionModel& load_weights_file(const std::string& file, nn::PerceptionStorage& storage);
const nn::CfnModel& load_weights_file(const std::string& file, nn::CfnStorage& storage);

}  // namespace cfn::sil
