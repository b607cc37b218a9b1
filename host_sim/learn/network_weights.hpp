// The hand-off between float training (host_sim/learn) and int8 quantization (tools/export):
// a trained network as plain layers with weights in a fixed, documented layout.
#pragma once

#include <string>
#include <vector>

namespace cfn::learn {

enum class LayerKind { Conv2d, Dense };

// One layer. Activations are HWC (channel fastest); a dense layer after convolutions reads the
// HWC tensor flattened in that order.
struct LayerWeights {
  LayerKind kind = LayerKind::Dense;
  int in_h = 1, in_w = 1, in_c = 0;  // dense: in_c = number of inputs, in_h = in_w = 1
  int out_c = 0;                     // output channels / units
  int kernel = 1, stride = 1, pad = 0;  // convolution only (square kernel, zero padding)
  bool relu = false;                    // ReLU fused after the layer
  std::vector<float> weights;           // conv: OHWI [out_c][kernel][kernel][in_c]; dense: [out_c][in_c]
  std::vector<float> bias;              // [out_c]
};

struct NetworkWeights {
  std::string name;                 // "perception", "cfn", "end2end"
  std::vector<LayerWeights> layers;  // in execution order
};

}  // namespace cfn::learn
