// The exporter: a QuantizedNetwork as C++ source for the firmware, firmware/weights/
// <net>_weights.{h,cpp}: const int8/int32 arrays, constexpr shapes static_assert-ed against
// shared/nn/network_spec.hpp, integer quantization parameters (float scales only in comments),
// the model hash (FNV-1a 64) and the format version.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "host_sim/learn/network_weights.hpp"
#include "tools/export/float_forward.hpp"  // ModelError
#include "tools/export/quantizer.hpp"

namespace cfn::exporter {

// The networks the firmware runs, by their CLI name.
enum class NetId { Perception, Cfn };
NetId parse_net_id(const std::string& name);  // "perception" | "cfn"; throws ModelError
const char* net_name(NetId id);                 // file stem: "perception" | "cfn"

struct GeneratedFiles {
  std::string header_name;  // e.g. "perception_weights.h"
  std::string header;
  std::string source_name;  // e.g. "perception_weights.cpp"
  std::string source;
};

// provenance: one or more lines for the header comment (where the weights come from).
GeneratedFiles generate_c_arrays(const QuantizedNetwork& q, NetId id, const std::string& provenance);

// Writes both files into out_dir (which must exist). Throws ExportError naming the file.
class ExportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
void write_files(const GeneratedFiles& files, const std::string& out_dir);

// Calibration inputs, as the float network reads them.
//  perception: a file of raw 64x48 uint8 gray frames back to back (size a multiple of 3072);
//  cfn: text, one input per line, 20 numbers separated by spaces or commas ('#' comments).
std::vector<std::vector<float>> load_calibration(NetId id, const std::string& path);

// The random-init stand-in: spec-shaped random network from `seed`, calibrated on `count`
// synthetic inputs from the same seed. What `cfn export --random-seed N` quantizes.
learn::NetworkWeights random_model(NetId id, uint64_t seed);
std::vector<std::vector<float>> random_calibration(NetId id, uint64_t seed, int count);
QuantizedNetwork quantize_for_firmware(NetId id, const learn::NetworkWeights& net,
                                       const std::vector<std::vector<float>>& calibration);
std::string random_provenance(NetId id, uint64_t seed, int count);

// A trained model file (host_sim/learn's format, docs/model-format.md) checked against the
// spec of `id`. Throws learn::ModelFileError (a std::runtime_error naming the file) on a bad
// file, ModelError when this build has no host_sim/learn.
learn::NetworkWeights load_model_weights(NetId id, const std::string& path);
bool model_files_supported();

// The run-time weights file of a quantized network (firmware/core/nn/model_blob.hpp writes
// it), and writing it to `path` (ExportError naming the file).
std::vector<uint8_t> model_blob(const QuantizedNetwork& q, NetId id);
void write_model_blob_file(const QuantizedNetwork& q, NetId id, const std::string& path);

constexpr int kDefaultCalibrationCount = 64;

// The trained perception network the firmware ships: firmware/weights/perception_weights.* are
// `cfn export --net perception --model kShippedPerceptionModel --calib kShippedPerceptionCalib`
// (paths relative to the source tree; `make train` writes them). Re-derived from those files
// by the exporter alone, so the pinned tests stay independent of the firmware kernels.
constexpr const char* kShippedPerceptionModel = "firmware/weights/trained/perception.cfnm";
constexpr const char* kShippedPerceptionCalib = "firmware/weights/trained/perception_calib.frames";
QuantizedNetwork shipped_perception_network(const std::string& source_dir);
std::string shipped_perception_provenance(const std::string& source_dir);
// The header comment of an export from a trained model file.
std::string trained_provenance(const std::string& model, const std::string& calib, std::size_t count);

}  // namespace cfn::exporter
