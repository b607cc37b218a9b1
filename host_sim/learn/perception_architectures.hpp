#pragma once

// Perception architectures the float trainer can train besides the spec's (shared/nn/
// network_spec.hpp), for measuring what the architecture costs (docs/training.md, "A wider
// trunk at the same budget"). Only the spec's network runs in the firmware: a file of another
// architecture carries its own network name, so the firmware's loaders, `cfn export` and every
// flight refuse it by name.

#include <array>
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

// A perception architecture by its `--arch` name: "spec" (the firmware's) or "wide-trunk".
struct PerceptionArchitecture {
  std::string network_name;  // written into model files: "perception" for the spec's only
  std::vector<spec::Layer> layers;
  bool in_firmware;  // only the spec's network can be quantized, exported and flown
};

inline PerceptionArchitecture perception_architecture(const std::string& arch) {
  if (arch == "spec")
    return {"perception", {spec::perception::kLayers.begin(), spec::perception::kLayers.end()}, true};
  if (arch == "wide-trunk")
    return {"perception-wide-trunk", {wide_trunk::kLayers.begin(), wide_trunk::kLayers.end()}, false};
  throw std::runtime_error("--arch '" + arch + "': expected spec or wide-trunk");
}

}  // namespace cfn::learn
