// Golden vectors for the firmware kernel tests that also run on the emulated Cortex-M7:
// small layers (odd shapes, saturating values) and the CFN network with inputs and the int8
// reference's outputs, written as a freestanding C++ header
// (tests/firmware/core/nn/golden/nn_golden.h). A host test regenerates the header and
// compares it with the committed one, so the vectors cannot go stale.
#pragma once

#include <cstdint>
#include <string>

namespace cfn::exporter {

constexpr uint64_t kGoldenSeed = 20190601;
std::string generate_golden_header(uint64_t seed = kGoldenSeed);

// Golden vectors of the committed perception weights (firmware/weights, whatever they are):
// synthetic frames and the reference's outputs, with the weights' model hash so that the
// firmware test reports a re-export instead of a wrong kernel
// (tests/firmware/core/nn/golden/perception_golden.h).
std::string generate_perception_golden_header(uint64_t seed = kGoldenSeed);

}  // namespace cfn::exporter
