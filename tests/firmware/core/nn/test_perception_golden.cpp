// The committed perception weights through Perception::infer reproduce the host reference's
// int8 outputs and Q16.16 waypoints bit for bit on synthetic and noise frames
// (golden/perception_golden.h), on the host and on the Cortex-M7 under QEMU.
#include <gtest/gtest.h>

#include "firmware/core/nn/network.hpp"
#include "firmware/weights/perception_weights.h"
#include "tests/firmware/core/nn/golden/perception_golden.h"

namespace {

namespace golden = cfn::golden::perception_frames;
constexpr int32_t kOut = cfn::spec::kWaypointValues;

// About 30 KiB of arena: static storage, not the test's stack.
cfn::nn::Perception perception(cfn::weights::perception::kModel);

TEST(NnPerceptionGolden, GoldenWasMadeForTheCommittedWeights) {
  EXPECT_TRUE(golden::kModelHash == cfn::weights::perception::kModelHash)
      << "perception_golden.h is for other weights: run `cfn nn golden`";
  EXPECT_TRUE(cfn::nn::compute_model_hash(cfn::spec::perception::kLayers, cfn::weights::perception::kModel) ==
              cfn::weights::perception::kModelHash);
}

void infer_matches_reference() {
  for (int32_t f = 0; f < golden::kFrameCount; ++f) {
    int32_t waypoints[kOut] = {};
    const cfn::nn::Status s = perception.infer(golden::kFrames + f * static_cast<int32_t>(cfn::nn::kFrameBytes), waypoints);
    EXPECT_EQ(static_cast<int>(s), static_cast<int>(cfn::nn::Status::Ok));
    for (int32_t i = 0; i < kOut; ++i) {
      EXPECT_EQ(perception.raw_output()[static_cast<std::size_t>(i)], golden::kExpectedInt8[f * kOut + i])
          << "frame " << f << " output " << i;
      EXPECT_EQ(waypoints[i], golden::kExpectedQ16[f * kOut + i]) << "frame " << f << " waypoint value " << i;
    }
  }
}

TEST(NnPerceptionGolden, InferMatchesReferenceOnSyntheticAndNoiseFrames) { infer_matches_reference(); }

#if !defined(__ARM_FEATURE_DSP)
// The host kernels' builds capped one by one (the test above took the most this CPU has, the
// VNNI build where it has AVX-512 VNNI): each gives the golden outputs for the shipped network.
TEST(NnPerceptionGolden, EveryHostKernelBuildGivesTheGoldenOutputs) {
  for (const cfn::nn::HostKernels cap : {cfn::nn::HostKernels::Baseline, cfn::nn::HostKernels::Avx2}) {
    cfn::nn::set_host_kernels(cap);
    SCOPED_TRACE(static_cast<int>(cfn::nn::host_kernels()));
    infer_matches_reference();
  }
  cfn::nn::set_host_kernels(cfn::nn::HostKernels::Auto);
}
#endif

}  // namespace
