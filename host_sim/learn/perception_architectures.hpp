#pragma once

// Perception architectures the float trainer can train besides the spec's (shared/nn/
// network_spec.hpp), for measuring what the architecture costs (docs/training.md, "A wider
// trunk at the same budget"). Only the spec's network runs in the firmware: a file of another
// architecture carries its own network name, so the firmware's loaders, `cfn export` and every
// flight refuse it by name.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "shared/nn/budget.hpp"
#include "shared/nn/network_spec.hpp"

namespace cfn::learn {

// The spec's trunk ends in 2 x 2 x 32 = 128 features, which its 1800-wide head then reads; this
// one spends the same budget the other way round: more channels in every conv (16, 32, 48, 64,
// 64: 256 features at 2 x 2) and a narrower head (1024, 512, 100). Fewer MACs than the spec's.
namespace wide_trunk {
constexpr spec::Layer c1 = spec::conv(spec::kFrameHeight, spec::kFrameWidth, spec::kFrameChannels, 16, 5);
constexpr spec::Layer c2 = spec::next_conv(c1, 32, 3);
constexpr spec::Layer c3 = spec::next_conv(c2, 48, 3);
constexpr spec::Layer c4 = spec::next_conv(c3, 64, 3);
constexpr spec::Layer c5 = spec::next_conv(c4, 64, 3);
constexpr std::array<spec::Layer, 9> kLayers{
    c1, c2, c3, c4, c5,
    spec::dense(c5.out_size(), 1024, true, true),
    spec::dense(1024, 512, true, true),
    spec::dense(512, 100, true, true),
    spec::dense(100, spec::kWaypointValues, false)};
}  // namespace wide_trunk

// The same limits as the spec's network (a board could run it with the same kernels).
static_assert(spec::budget::layers_chain(wide_trunk::kLayers), "wide-trunk: layers do not chain");
static_assert(spec::budget::total_macs(wide_trunk::kLayers) <= spec::budget::kMaxMacsPerFrame,
              "wide-trunk: over the MAC budget");
static_assert(spec::budget::total_macs(wide_trunk::kLayers) <= spec::budget::total_macs(spec::perception::kLayers),
              "wide-trunk: more MACs than the spec's network");
static_assert(spec::budget::total_weight_bytes(wide_trunk::kLayers) <= spec::budget::kMaxWeightBytes,
              "wide-trunk: over the weight budget");
static_assert(spec::budget::arena_bytes(wide_trunk::kLayers) <= spec::budget::kMaxArenaBytes,
              "wide-trunk: over the arena budget");

// The number of attitude inputs (attitude_bytes, below).
inline constexpr int kAttitudeInputs = 3;

// The spec's network with the vehicle's attitude as an input: the spec's convs, then the
// attitude's kAttitudeInputs values (attitude_bytes) joined to the 128 trunk features before the
// spec's head (the End2End baseline's join, learn::End2EndModel). The question it answers: at
// PID2's steep attitudes the camera may see neither the horizon nor the near track, and the
// network must then guess the body's tilt from the ground's texture; the flight controller
// knows it (docs/training.md, "The attitude as an input").
namespace attitude_input {
constexpr std::array<spec::Layer, 5> kTrunk{spec::perception::c1, spec::perception::c2, spec::perception::c3,
                                            spec::perception::c4, spec::perception::c5};
constexpr int32_t kJoined = spec::perception::kTrunkOut + kAttitudeInputs;
constexpr std::array<spec::Layer, 4> kHead{
    spec::dense(kJoined, 1800, true, true),
    spec::dense(1800, 800, true, true),
    spec::dense(800, 100, true, true),
    spec::dense(100, spec::kWaypointValues, false)};
}  // namespace attitude_input
static_assert(spec::budget::total_macs(attitude_input::kTrunk) + spec::budget::total_macs(attitude_input::kHead) <=
                  spec::budget::kMaxMacsPerFrame,
              "attitude: over the MAC budget");
static_assert(spec::budget::total_weight_bytes(attitude_input::kTrunk) +
                      spec::budget::total_weight_bytes(attitude_input::kHead) <=
                  spec::budget::kMaxWeightBytes,
              "attitude: over the weight budget");

// The vehicle's attitude as the `attitude` architecture reads it: the world's up direction in the
// body frame (FLU), u = q^-1 (0, 0, 1), each component in [-1, 1] stored as the byte
// round((u + 1) * 127.5), so a dataset keeps its inputs as bytes (InputEncoding::Unit8) and the
// network reads each as byte / 255 like the frame's pixels (steps of 0.45 degrees). Up carries
// roll and pitch and not yaw, which the waypoints in the body frame do not depend on; a
// perturbed view's yaw offset (a turn about the world's vertical) leaves it unchanged.
inline std::array<uint8_t, kAttitudeInputs> attitude_bytes(const Eigen::Quaterniond& attitude) {
  const Eigen::Vector3d up = attitude.normalized().conjugate() * Eigen::Vector3d::UnitZ();
  std::array<uint8_t, kAttitudeInputs> b{};
  for (int i = 0; i < kAttitudeInputs; ++i)
    b[static_cast<std::size_t>(i)] = static_cast<uint8_t>(std::clamp(std::lround((up[i] + 1.0) * 127.5), 0L, 255L));
  return b;
}

// A perception architecture by its `--arch` name: "spec" (the firmware's), "wide-trunk" or
// "attitude".
struct PerceptionArchitecture {
  std::string network_name;  // written into model files: "perception" for the spec's only
  std::vector<spec::Layer> layers;
  bool in_firmware;  // only the spec's network can be quantized, exported and flown
  // 0: the layers are one chain reading the frame. Else the first trunk_layers read the frame
  // and the rest read [trunk output | side_inputs values that follow the frame in a sample].
  std::size_t trunk_layers = 0;
  int side_inputs = 0;
  // A sample's inputs: the frame's bytes, then the side inputs'.
  int input_size() const { return layers.front().in_size() + side_inputs; }
};

inline PerceptionArchitecture perception_architecture(const std::string& arch) {
  if (arch == "spec")
    return {"perception", {spec::perception::kLayers.begin(), spec::perception::kLayers.end()}, true};
  if (arch == "wide-trunk")
    return {"perception-wide-trunk", {wide_trunk::kLayers.begin(), wide_trunk::kLayers.end()}, false};
  if (arch == "attitude") {
    std::vector<spec::Layer> layers(attitude_input::kTrunk.begin(), attitude_input::kTrunk.end());
    layers.insert(layers.end(), attitude_input::kHead.begin(), attitude_input::kHead.end());
    return {"perception-attitude", layers, false, attitude_input::kTrunk.size(), kAttitudeInputs};
  }
  throw std::runtime_error("--arch '" + arch + "': expected spec, wide-trunk or attitude");
}

}  // namespace cfn::learn
