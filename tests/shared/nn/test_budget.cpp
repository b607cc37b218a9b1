// The embedded budget computed from the specs: MACs, weight bytes and arena bytes per layer
// checked against hand arithmetic, and the frame totals inside the 4 M MAC / 2 MiB / 256 KiB
// budget (also static_asserted in shared/nn/budget.hpp).
#include <gtest/gtest.h>

#include "shared/nn/budget.hpp"

namespace {

namespace spec = cfn::spec;
namespace budget = cfn::spec::budget;

TEST(NnBudget, PerLayerMacsMatchHandArithmetic) {
  const auto& p = spec::perception::kLayers;
  EXPECT_EQ(p[0].macs(), int64_t{24} * 32 * 20 * 5 * 5 * 1);  // 5x5 stride 2 on 48x64x1
  EXPECT_EQ(p[1].macs(), int64_t{12} * 16 * 24 * 3 * 3 * 20);
  EXPECT_EQ(p[4].macs(), int64_t{2} * 2 * 32 * 3 * 3 * 30);
  EXPECT_EQ(p[5].macs(), int64_t{128} * 1800);
  EXPECT_EQ(p[6].macs(), int64_t{1800} * 800);
}

TEST(NnBudget, TotalsAreSumsOverLayers) {
  EXPECT_EQ(budget::total_macs(spec::perception::kLayers), int64_t{3380924});
  EXPECT_EQ(budget::total_macs(spec::cfn_net::kLayers), int64_t{20 * 64 + 64 * 32 + 32 * 16 + 16 * 4});
  EXPECT_EQ(budget::total_weight_bytes(spec::cfn_net::kLayers), int64_t{3904});
  EXPECT_EQ(budget::total_weight_bytes(spec::perception::kLayers),
            int64_t{500 + 4320 + 6048 + 7560 + 8640 + 230400 + 1440000 + 80000 + 1500});
  EXPECT_EQ(budget::total_param_bytes(spec::cfn_net::kLayers), int64_t{(64 + 32 + 16 + 4) * 12});
}

TEST(NnBudget, ArenaIsTwoBuffersOfLargestActivation) {
  EXPECT_EQ(budget::max_activation(spec::perception::kLayers), 24 * 32 * 20);
  EXPECT_EQ(budget::arena_bytes(spec::perception::kLayers), int64_t{2 * 15360});
  EXPECT_EQ(budget::max_activation(spec::cfn_net::kLayers), 64);
  EXPECT_EQ(budget::kFrameArenaBytes, int64_t{2 * 15360});
}

TEST(NnBudget, FrameFitsTheEmbeddedBudget) {
  EXPECT_EQ(budget::kFrameMacs, int64_t{3380924 + 3904});
  EXPECT_LE(budget::kFrameMacs, int64_t{4000000});
  EXPECT_LE(budget::kFrameWeightBytes, int64_t{2 * 1024 * 1024});
  EXPECT_LE(budget::kFrameArenaBytes, int64_t{256 * 1024});
}

TEST(NnBudget, LayersChainDetectsABrokenChain) {
  EXPECT_TRUE(budget::layers_chain(spec::perception::kLayers));
  constexpr std::array<spec::Layer, 2> broken{spec::dense(10, 5, true), spec::dense(6, 2, false)};
  EXPECT_FALSE(budget::layers_chain(broken));
}

}  // namespace
