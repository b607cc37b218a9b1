// The firmware's view of a quantized network: a QuantizedModel<N> whose pointers look into the
// exporter's arrays, i.e. the same constants generate_c_arrays writes as C source, flown at run
// time through the same int8 kernels (cfn eval's policies, run-time weights files, tests).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "firmware/core/nn/network.hpp"
#include "tools/export/exporter.hpp"

namespace cfn::exporter {

// `q` must outlive the view, and so must `inputs`, which receives the per-input conversions
// (the CFN's, weights format 2; empty for perception) that the view points into.
template <std::size_t N>
nn::QuantizedModel<N> firmware_view(const QuantizedNetwork& q, std::vector<nn::InputQuantization>& inputs) {
  if (q.layers.size() != N) throw ExportError("network '" + q.name + "' has " + std::to_string(q.layers.size()) +
                                              " layers, the spec " + std::to_string(N));
  nn::QuantizedModel<N> m{};
  for (std::size_t i = 0; i < N; ++i) {
    const QuantizedLayerData& d = q.layers[i];
    m.layers[i] = nn::QuantizedLayer{d.weights.data(), d.bias.data(), d.multiplier.data(), d.shift.data(),
                                     d.input.zero_point, d.output.zero_point};
  }
  m.io = {q.input.zero_point,  q.input_from_q16.multiplier,  q.input_from_q16.shift,
          q.output.zero_point, q.output_to_q16.multiplier, q.output_to_q16.shift};
  inputs.clear();
  for (const auto& in : q.inputs) inputs.push_back({in.quant.zero_point, in.from_q16.multiplier, in.from_q16.shift});
  m.inputs = inputs.empty() ? nullptr : inputs.data();
  m.input_count = static_cast<int32_t>(inputs.size());
  m.model_hash = model_hash(q);
  m.format_version = nn::kWeightsFormatVersion;
  return m;
}

}  // namespace cfn::exporter
