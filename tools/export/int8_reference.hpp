// The golden integer reference of the int8 kernels: plain loops over QuantizedNetwork, written
// apart from firmware/core/nn (no shared code) so that the firmware kernels are checked against
// an independent reading of the same arithmetic. Slow on purpose: clarity over speed.
//
// Arithmetic (docs/nn-int8.md): acc = sum (x - input_zp) * w, then bias added saturating to
// int32; requantized by reference_requantize(); + output_zp; clamped to [-128, 127], and to
// [output_zp, 127] when the layer has a fused ReLU.
#pragma once

#include <cstdint>
#include <vector>

#include "tools/export/quantizer.hpp"

namespace cfn::exporter {

// round(a * b / 2^31), ties toward +infinity; INT32_MIN * INT32_MIN saturates to INT32_MAX.
int32_t reference_high_mul(int32_t a, int32_t b);
// x / 2^exponent, ties away from zero; exponent in [0, 31].
int32_t reference_divide_by_pot(int32_t x, int exponent);
// The saturating left shift (shift > 0), the high multiply, then the right shift (shift < 0).
int32_t reference_requantize(int32_t acc, int32_t multiplier, int32_t shift);

std::vector<int8_t> reference_layer(const QuantizedLayerData& layer, const std::vector<int8_t>& input);
std::vector<int8_t> reference_network(const QuantizedNetwork& net, const std::vector<int8_t>& input);

// Q16.16 raw <-> int8 at the network boundary, as CfnNet / Perception do it. The input is
// network input number `index` (its own InputChannel; throws ModelError when the network has
// no per-input quantization or no such input).
int8_t reference_quantize_q16(const QuantizedNetwork& net, int index, int32_t raw_q16);
int32_t reference_dequantize_q16(const QuantizedNetwork& net, int8_t q);

}  // namespace cfn::exporter
