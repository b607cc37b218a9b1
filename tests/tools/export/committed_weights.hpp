// Where the committed firmware/weights come from, for the tests that pin them: perception is
// the export of the trained model shipped in firmware/weights/trained/ (exporter.hpp,
// shipped_perception_network); the CFN is the export of the model `cfn learn` learned
// (firmware/weights/models/, docs/training.md), calibrated on the inputs it wrote from its
// database D, exported from the repository root:
//   cfn export --net cfn --model firmware/weights/models/cfn.cfnm
//              --calib firmware/weights/models/cfn_calib.txt --out firmware/weights
#pragma once

#include <string>
#include <vector>

#include "tools/export/exporter.hpp"
#include "tools/export/random_model.hpp"

namespace cfn::exporter::committed {

inline const std::string kCfnModel = "firmware/weights/models/cfn.cfnm";
inline const std::string kCfnCalibration = "firmware/weights/models/cfn_calib.txt";

inline std::string in_source(const std::string& relative) { return std::string(CFN_SOURCE_DIR) + "/" + relative; }

inline learn::NetworkWeights cfn_model() { return load_model_weights(NetId::Cfn, in_source(kCfnModel)); }
inline std::vector<std::vector<float>> cfn_calibration() {
  return load_calibration(NetId::Cfn, in_source(kCfnCalibration));
}

// The quantized network the committed arrays of `id` were generated from.
inline QuantizedNetwork network(NetId id) {
  if (id == NetId::Cfn) return quantize_for_firmware(NetId::Cfn, cfn_model(), cfn_calibration());
  return shipped_perception_network(CFN_SOURCE_DIR);
}

// The exact files `cfn export` wrote for the committed arrays of `id`.
inline GeneratedFiles files(NetId id) {
  if (id == NetId::Cfn) {
    const auto calib = cfn_calibration();
    return generate_c_arrays(quantize_for_firmware(NetId::Cfn, cfn_model(), calib), NetId::Cfn,
                             "Trained model " + kCfnModel + ", calibrated on " + std::to_string(calib.size()) +
                                 " inputs from " + kCfnCalibration + ".");
  }
  return generate_c_arrays(shipped_perception_network(CFN_SOURCE_DIR), id,
                           shipped_perception_provenance(CFN_SOURCE_DIR));
}

}  // namespace cfn::exporter::committed
