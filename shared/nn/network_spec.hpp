// One constexpr description per network, used by the host trainer, the quantizer/exporter and
// the firmware inference alike, so the three cannot disagree about shapes.
//
// Tensors are HWC (channel fastest). Convolutions: square kernel, zero padding, stride 2,
// no pooling, ReLU after every convolution. Output size: (in + 2*pad - kernel) / stride + 1.
// The first convolution uses a 5x5 kernel (pad 2) to see a wider patch of the 64x48 frame; the
// others use 3x3 (pad 1), which keeps the whole perception network inside the MAC budget.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace cfn::spec {

enum class Op : uint8_t { Conv2d, Dense };

struct Layer {
  Op op;
  int32_t in_h, in_w, in_c;  // dense: in_h = in_w = 1, in_c = inputs
  int32_t out_c;
  int32_t kernel, stride, pad;  // dense: 1, 1, 0
  bool relu;
  bool dropout_after;  // training only: dropout 0.5 on this layer's output

  constexpr int32_t out_h() const { return op == Op::Conv2d ? (in_h + 2 * pad - kernel) / stride + 1 : 1; }
  constexpr int32_t out_w() const { return op == Op::Conv2d ? (in_w + 2 * pad - kernel) / stride + 1 : 1; }
  constexpr int32_t in_size() const { return in_h * in_w * in_c; }
  constexpr int32_t out_size() const { return out_h() * out_w() * out_c; }
  constexpr int32_t weight_count() const { return out_c * kernel * kernel * in_c; }
  constexpr int64_t macs() const { return int64_t{out_h()} * out_w() * out_c * kernel * kernel * in_c; }
};

constexpr Layer conv(int32_t h, int32_t w, int32_t c, int32_t out_c, int32_t k) {
  return Layer{Op::Conv2d, h, w, c, out_c, k, 2, k / 2, true, false};
}
constexpr Layer next_conv(const Layer& prev, int32_t out_c, int32_t k) {
  return conv(prev.out_h(), prev.out_w(), prev.out_c, out_c, k);
}
constexpr Layer dense(int32_t in, int32_t out, bool relu, bool dropout_after = false) {
  return Layer{Op::Dense, 1, 1, in, out, 1, 1, 0, relu, dropout_after};
}

// The camera frame as the networks see it: 64 x 48, one 8-bit gray channel.
constexpr int32_t kFrameWidth = 64;
constexpr int32_t kFrameHeight = 48;
constexpr int32_t kFrameChannels = 1;

constexpr int32_t kWaypointCount = 5;
constexpr int32_t kWaypointValues = kWaypointCount * 3;  // x, y, z per waypoint, body frame (m)
// Vehicle state fed to the CFN and End2End: roll, pitch (rad), body velocity x, y, z (m/s).
// Yaw is left out on purpose: the waypoints are already in the body frame.
constexpr int32_t kStateValues = 5;
constexpr int32_t kStickValues = 4;  // T, A, E, R

namespace perception {
constexpr Layer c1 = conv(kFrameHeight, kFrameWidth, kFrameChannels, 20, 5);
constexpr Layer c2 = next_conv(c1, 24, 3);
constexpr Layer c3 = next_conv(c2, 28, 3);
constexpr Layer c4 = next_conv(c3, 30, 3);
constexpr Layer c5 = next_conv(c4, 32, 3);
constexpr int32_t kTrunkOut = c5.out_size();
constexpr std::array<Layer, 9> kLayers{
    c1, c2, c3, c4, c5,
    dense(kTrunkOut, 1800, true, true),
    dense(1800, 800, true, true),
    dense(800, 100, true, true),
    dense(100, kWaypointValues, false)};
}  // namespace perception

namespace cfn_net {
constexpr int32_t kInputs = kWaypointValues + kStateValues;
constexpr std::array<Layer, 4> kLayers{
    dense(kInputs, 64, true),
    dense(64, 32, true, true),  // dropout 0.5 on the second layer while training
    dense(32, 16, true),
    dense(16, kStickValues, false)};
}  // namespace cfn_net

// The paper's End2End baseline: the perception trunk, the vehicle state joined to the
// flattened trunk output before the fully connected layers, output TAER.
namespace end2end {
constexpr std::array<Layer, 5> kTrunk{perception::c1, perception::c2, perception::c3,
                                      perception::c4, perception::c5};
constexpr int32_t kJoined = perception::kTrunkOut + kStateValues;
constexpr std::array<Layer, 4> kHead{
    dense(kJoined, 1800, true, true),
    dense(1800, 800, true, true),
    dense(800, 100, true, true),
    dense(100, kStickValues, false)};
}  // namespace end2end

}  // namespace cfn::spec
