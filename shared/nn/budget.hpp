// The embedded budget of the networks, computed from the specs in network_spec.hpp.
//
// Units: multiply-accumulates (MACs) per inference, bytes of int8 weights, bytes of int32
// bias + requantization parameters, bytes of activation arena. The budget is for one camera
// frame on the flight controller: perception + CFN together at most 4 million MACs (at about
// 1.4 cycles per MAC on a 480 MHz Cortex-M7 that is about 12 ms, inside the 16.7 ms of a 60 Hz
// frame), int8 weights at most 2 MiB, activation arena at most 256 KiB.
//
// Arena model (CMSIS-NN style, caller-owned): two ping-pong buffers, each as large as the
// largest activation tensor of the network (input included); the kernels need no scratch.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "shared/nn/network_spec.hpp"

namespace cfn::spec::budget {

constexpr int64_t kMaxMacsPerFrame = 4'000'000;
constexpr int64_t kMaxWeightBytes = 2 * 1024 * 1024;
constexpr int64_t kMaxArenaBytes = 256 * 1024;

// Bytes of per-layer constants besides the int8 weights: int32 bias, int32 Q31 multiplier and
// int32 shift per output channel.
constexpr int64_t param_bytes(const Layer& l) { return int64_t{l.out_c} * 3 * 4; }
constexpr int64_t weight_bytes(const Layer& l) { return int64_t{l.weight_count()}; }

template <std::size_t N>
constexpr int64_t total_macs(const std::array<Layer, N>& layers) {
  int64_t sum = 0;
  for (std::size_t i = 0; i < N; ++i) sum += layers[i].macs();
  return sum;
}

template <std::size_t N>
constexpr int64_t total_weight_bytes(const std::array<Layer, N>& layers) {
  int64_t sum = 0;
  for (std::size_t i = 0; i < N; ++i) sum += weight_bytes(layers[i]);
  return sum;
}

template <std::size_t N>
constexpr int64_t total_param_bytes(const std::array<Layer, N>& layers) {
  int64_t sum = 0;
  for (std::size_t i = 0; i < N; ++i) sum += param_bytes(layers[i]);
  return sum;
}

// The largest activation tensor (in elements = int8 bytes), the network input included.
template <std::size_t N>
constexpr int32_t max_activation(const std::array<Layer, N>& layers) {
  int32_t m = 0;
  for (std::size_t i = 0; i < N; ++i) {
    if (layers[i].in_size() > m) m = layers[i].in_size();
    if (layers[i].out_size() > m) m = layers[i].out_size();
  }
  return m;
}

// Arena bytes: two ping-pong buffers of the largest activation.
template <std::size_t N>
constexpr int64_t arena_bytes(const std::array<Layer, N>& layers) {
  return 2 * int64_t{max_activation(layers)};
}

// True when every layer reads exactly what the previous one wrote (element counts chain).
template <std::size_t N>
constexpr bool layers_chain(const std::array<Layer, N>& layers) {
  for (std::size_t i = 1; i < N; ++i) {
    if (layers[i].in_size() != layers[i - 1].out_size()) return false;
  }
  return true;
}

// One frame: perception, then the CFN on its waypoints. The two networks run one after the
// other, so they can share one arena: its size is the larger of the two.
constexpr int64_t kFrameMacs = total_macs(perception::kLayers) + total_macs(cfn_net::kLayers);
constexpr int64_t kFrameWeightBytes =
    total_weight_bytes(perception::kLayers) + total_weight_bytes(cfn_net::kLayers);
constexpr int64_t kFrameArenaBytes = arena_bytes(perception::kLayers) > arena_bytes(cfn_net::kLayers)
                                         ? arena_bytes(perception::kLayers)
                                         : arena_bytes(cfn_net::kLayers);

static_assert(layers_chain(perception::kLayers), "perception layers do not chain");
static_assert(layers_chain(cfn_net::kLayers), "CFN layers do not chain");
static_assert(perception::kLayers[0].in_size() == kFrameWidth * kFrameHeight * kFrameChannels,
              "perception input is not the camera frame");
static_assert(perception::kLayers.back().out_size() == kWaypointValues, "perception output");
static_assert(cfn_net::kLayers.back().out_size() == kStickValues, "CFN output");
static_assert(kFrameMacs <= kMaxMacsPerFrame, "perception + CFN exceed 4 M MACs per frame");
static_assert(kFrameWeightBytes <= kMaxWeightBytes, "int8 weights exceed 2 MiB");
static_assert(kFrameArenaBytes <= kMaxArenaBytes, "activation arena exceeds 256 KiB");

}  // namespace cfn::spec::budget
