// The firmware int8 kernels (firmware/core/nn) against the host integer reference, bit for
// bit: random layers of odd shapes and saturating values, the requantization on random
// operands, and the committed perception / CFN weights on synthetic and noise frames. The
// committed CFN is the seed-1 random export; the committed perception network is the export of
// the shipped trained model (firmware/weights/trained), re-derived here by the exporter alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <limits>

#include "firmware/core/nn/kernels.hpp"
#include "firmware/core/nn/network.hpp"
#include "firmware/weights/cfn_weights.h"
#include "firmware/weights/perception_weights.h"
#include "tools/export/exporter.hpp"
#include "tools/export/int8_reference.hpp"
#include "tools/export/random_model.hpp"
#include "tests/tools/export/committed_weights.hpp"

namespace {

using namespace cfn::exporter;
namespace nn = cfn::nn;

constexpr uint64_t kCommittedSeed = 1;  // firmware/weights/*_weights.h say so in their comment

TEST(BitExactRequantize, FirmwareEqualsReferenceOnRandomOperands) {
  SeededRandom rng(2);
  for (int i = 0; i < 300000; ++i) {
    const int32_t acc = static_cast<int32_t>(rng.next()) >> rng.integer(0, 31);
    const int32_t m = static_cast<int32_t>(rng.next());
    const int32_t shift = rng.integer(nn::kMinShift, nn::kMaxShift);
    ASSERT_EQ(nn::requantize(acc, m, shift), reference_requantize(acc, m, shift)) << acc << " " << m << " " << shift;
  }
}

// A random quantized layer; `extreme` puts inputs at -128/127, weights at +-127, some biases
// near the int32 limits and some left shifts.
QuantizedLayerData random_layer(SeededRandom& rng, const cfn::spec::Layer& s, bool extreme) {
  QuantizedLayerData d;
  d.shape = s;
  d.input.zero_point = extreme ? (rng.integer(0, 1) ? 127 : -128) : rng.integer(-128, 127);
  d.output.zero_point = rng.integer(-128, 127);
  d.weights.resize(static_cast<std::size_t>(s.weight_count()));
  for (auto& w : d.weights) w = static_cast<int8_t>(extreme ? (rng.integer(0, 1) ? 127 : -127) : rng.integer(-127, 127));
  const int fan_in = s.kernel * s.kernel * s.in_c;
  for (int c = 0; c < s.out_c; ++c) {
    int32_t b = rng.integer(-300 * fan_in, 300 * fan_in);
    if (extreme && rng.integer(0, 3) == 0) b = rng.integer(0, 1) ? std::numeric_limits<int32_t>::max() - rng.integer(0, 1000)
                                                                : std::numeric_limits<int32_t>::min() + rng.integer(0, 1000);
    d.bias.push_back(b);
    auto m = quantize_multiplier(rng.uniform(0.2, 4.0) / (30.0 * fan_in));
    if (extreme && rng.integer(0, 4) == 0) m = {static_cast<int32_t>((1u << 30) + rng.next() % (1u << 30)), rng.integer(1, 8)};
    d.multiplier.push_back(m.multiplier);
    d.shift.push_back(m.shift);
  }
  return d;
}

std::vector<int8_t> random_input(SeededRandom& rng, int n, bool extreme) {
  std::vector<int8_t> v(static_cast<std::size_t>(n));
  for (auto& x : v) x = static_cast<int8_t>(extreme ? (rng.integer(0, 1) ? 127 : -128) : rng.integer(-128, 127));
  return v;
}

std::vector<int8_t> run_firmware(const QuantizedLayerData& d, const std::vector<int8_t>& in) {
  const nn::QuantizedLayer q{d.weights.data(), d.bias.data(), d.multiplier.data(), d.shift.data(),
                             d.input.zero_point, d.output.zero_point};
  std::vector<int8_t> out(static_cast<std::size_t>(d.shape.out_size()), 0);
  const nn::Status s = nn::run_layer(d.shape, q, in.data(), out.data());
  EXPECT_EQ(static_cast<int>(s), static_cast<int>(nn::Status::Ok));
  return out;
}

TEST(BitExactConv, RandomOddShapesStridesAndPaddingMatchReference) {
  SeededRandom rng(3);
  for (int t = 0; t < 400; ++t) {
    const int k = std::vector<int>{1, 3, 5}[static_cast<std::size_t>(rng.integer(0, 2))];
    const int in_h = rng.integer(1, 11), in_w = rng.integer(1, 11);
    const int stride = rng.integer(1, 3), pad = rng.integer(0, k - 1);
    const cfn::spec::Layer s{cfn::spec::Op::Conv2d, in_h, in_w, rng.integer(1, 31), rng.integer(1, 33), k, stride, pad,
                             rng.integer(0, 1) == 1, false};
    if (s.out_h() <= 0 || s.out_w() <= 0) continue;
    const bool extreme = t % 4 == 0;
    const auto d = random_layer(rng, s, extreme);
    const auto in = random_input(rng, s.in_size(), extreme);
    ASSERT_EQ(run_firmware(d, in), reference_layer(d, in))
        << "case " << t << ": " << in_h << "x" << in_w << "x" << s.in_c << " -> " << s.out_c << " k" << k << " s" << stride
        << " p" << pad;
  }
}

TEST(BitExactConv, ThirtyChannelNonSquareAndOnePixelShapes) {
  SeededRandom rng(4);
  const cfn::spec::Layer shapes[] = {
      {cfn::spec::Op::Conv2d, 6, 8, 28, 30, 3, 2, 1, true, false},   // the spec's conv4, 30 channels
      {cfn::spec::Op::Conv2d, 3, 4, 30, 32, 3, 2, 1, true, false},   // conv5 on 30 channels, non-square
      {cfn::spec::Op::Conv2d, 1, 1, 30, 30, 3, 2, 1, false, false},  // one pixel
      {cfn::spec::Op::Conv2d, 48, 64, 1, 20, 5, 2, 2, true, false},  // conv1 on a full frame
  };
  for (const auto& s : shapes)
    for (bool extreme : {false, true}) {
      const auto d = random_layer(rng, s, extreme);
      const auto in = random_input(rng, s.in_size(), extreme);
      ASSERT_EQ(run_firmware(d, in), reference_layer(d, in)) << s.in_h << "x" << s.in_w << "x" << s.in_c << " " << extreme;
    }
}

TEST(BitExactDense, RandomSizesAndSaturatingValuesMatchReference) {
  SeededRandom rng(5);
  for (int t = 0; t < 300; ++t) {
    const cfn::spec::Layer s = cfn::spec::dense(rng.integer(1, 300), rng.integer(1, 40), rng.integer(0, 1) == 1);
    const bool extreme = t % 3 == 0;
    const auto d = random_layer(rng, s, extreme);
    const auto in = random_input(rng, s.in_size(), extreme);
    ASSERT_EQ(run_firmware(d, in), reference_layer(d, in)) << "case " << t << " " << s.in_c << " -> " << s.out_c;
  }
}

QuantizedNetwork committed_network(NetId id) { return cfn::exporter::committed::network(id); }

TEST(CommittedWeights, AreTheirRecordedExportsAndHashTheirArrays) {
  EXPECT_EQ(model_hash(committed_network(NetId::Perception)), cfn::weights::perception::kModelHash);
  EXPECT_EQ(model_hash(committed_network(NetId::Cfn)), cfn::weights::cfn_net::kModelHash);
  // The firmware recomputes the same hash from the linked arrays (a hand edit would show).
  EXPECT_EQ(nn::compute_model_hash(cfn::spec::perception::kLayers, cfn::weights::perception::kModel),
            cfn::weights::perception::kModelHash);
  EXPECT_EQ(nn::compute_model_hash(cfn::spec::cfn_net::kLayers, cfn::weights::cfn_net::kModel),
            cfn::weights::cfn_net::kModelHash);
  EXPECT_EQ(cfn::weights::perception::kModel.format_version, nn::kWeightsFormatVersion);
}

TEST(PerceptionInfer, MatchesReferenceOnSyntheticAndNoiseFrames) {
  const QuantizedNetwork ref = committed_network(NetId::Perception);
  auto perception = std::make_unique<nn::Perception>(cfn::weights::perception::kModel);
  auto frames = synthetic_frames(77, 12);
  SeededRandom rng(78);
  for (int f = 0; f < 3; ++f) {  // uniform noise, and all-black / all-white saturating frames
    std::vector<uint8_t> noise(nn::kFrameBytes);
    for (auto& p : noise) p = static_cast<uint8_t>(rng.integer(0, 255));
    frames.push_back(noise);
  }
  frames.push_back(std::vector<uint8_t>(nn::kFrameBytes, 0));
  frames.push_back(std::vector<uint8_t>(nn::kFrameBytes, 255));
  for (std::size_t f = 0; f < frames.size(); ++f) {
    std::vector<int8_t> in;
    for (uint8_t p : frames[f]) in.push_back(static_cast<int8_t>(p - 128));
    const auto expected = reference_network(ref, in);
    int32_t waypoints[cfn::spec::kWaypointValues] = {};
    ASSERT_EQ(static_cast<int>(perception->infer(frames[f].data(), waypoints)), static_cast<int>(nn::Status::Ok));
    for (int i = 0; i < cfn::spec::kWaypointValues; ++i) {
      EXPECT_EQ(perception->raw_output()[static_cast<std::size_t>(i)], expected[static_cast<std::size_t>(i)]) << "frame " << f;
      EXPECT_EQ(waypoints[i], reference_dequantize_q16(ref, expected[static_cast<std::size_t>(i)])) << "frame " << f;
    }
  }
}

TEST(CfnInfer, MatchesReferenceIncludingOutOfRangeInputs) {
  const QuantizedNetwork ref = committed_network(NetId::Cfn);
  nn::CfnNet cfn_net(cfn::weights::cfn_net::kModel);
  SeededRandom rng(79);
  for (int t = 0; t < 200; ++t) {
    int32_t in_q16[cfn::spec::cfn_net::kInputs];
    std::vector<int8_t> in;
    for (int i = 0; i < cfn::spec::cfn_net::kInputs; ++i) {
      // Mostly inside the calibrated range, every 5th case far outside (saturates to int8).
      const double v = t % 5 == 0 ? rng.uniform(-30000, 30000) : rng.uniform(-5, 15);
      in_q16[i] = static_cast<int32_t>(std::lround(v * 65536));
      in.push_back(reference_quantize_q16(ref, i, in_q16[i]));
    }
    const auto expected = reference_network(ref, in);
    int32_t taer[cfn::spec::kStickValues] = {};
    ASSERT_EQ(static_cast<int>(cfn_net.infer(in_q16, taer)), static_cast<int>(nn::Status::Ok));
    for (int i = 0; i < cfn::spec::kStickValues; ++i) {
      EXPECT_EQ(cfn_net.raw_output()[static_cast<std::size_t>(i)], expected[static_cast<std::size_t>(i)]) << "case " << t;
      EXPECT_EQ(taer[i], reference_dequantize_q16(ref, expected[static_cast<std::size_t>(i)])) << "case " << t;
    }
  }
}

}  // namespace
