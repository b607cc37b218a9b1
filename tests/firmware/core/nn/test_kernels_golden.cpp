// The firmware int8 kernels reproduce the host integer reference bit for bit (golden vectors
// in golden/nn_golden.h): requantization, convolutions of odd shapes, dense layers with
// saturating values, and the whole CFN through run_network and CfnNet::infer.
#include <gtest/gtest.h>

#include "firmware/core/nn/kernels.hpp"
#include "firmware/core/nn/network.hpp"
#include "tests/firmware/core/nn/golden/nn_golden.h"

namespace {

using cfn::nn::QuantizedLayer;
using cfn::nn::Status;

constexpr int kOk = static_cast<int>(Status::Ok);

template <typename Case>
QuantizedLayer layer_of() {
  return QuantizedLayer{Case::kWeights, Case::kBias, Case::kMultiplier, Case::kShift, Case::kInputZeroPoint,
                        Case::kOutputZeroPoint};
}

// Runs one golden layer case and counts the output elements that differ from the reference.
template <typename Case>
int mismatches(int& status) {
  constexpr int32_t n = Case::kLayer.out_size();
  int8_t out[n];
  for (int32_t i = 0; i < n; ++i) out[i] = 0;
  const QuantizedLayer q = layer_of<Case>();
  status = static_cast<int>(cfn::nn::run_layer(Case::kLayer, q, Case::kInput, out));
  int bad = 0;
  for (int32_t i = 0; i < n; ++i) {
    if (out[i] != Case::kExpected[i]) ++bad;
  }
  return bad;
}

#define CFN_GOLDEN_CASE(Name, ns)                                                              \
  struct Name {                                                                                \
    static constexpr auto kLayer = cfn::golden::ns::kLayer;                                    \
    static constexpr const int8_t* kWeights = cfn::golden::ns::kWeights;                       \
    static constexpr const int32_t* kBias = cfn::golden::ns::kBias;                            \
    static constexpr const int32_t* kMultiplier = cfn::golden::ns::kMultiplier;                \
    static constexpr const int32_t* kShift = cfn::golden::ns::kShift;                          \
    static constexpr int32_t kInputZeroPoint = cfn::golden::ns::kInputZeroPoint;               \
    static constexpr int32_t kOutputZeroPoint = cfn::golden::ns::kOutputZeroPoint;             \
    static constexpr const int8_t* kInput = cfn::golden::ns::kInput;                           \
    static constexpr const int8_t* kExpected = cfn::golden::ns::kExpected;                     \
  }

CFN_GOLDEN_CASE(ConvOdd, conv_odd_shape);
CFN_GOLDEN_CASE(ConvOnePixel, conv_one_pixel);
CFN_GOLDEN_CASE(Conv5x5Stride1, conv_5x5_stride1);
CFN_GOLDEN_CASE(ConvPointwise, conv_pointwise);
CFN_GOLDEN_CASE(DenseSaturating, dense_saturating);
CFN_GOLDEN_CASE(DensePlain, dense_plain);

TEST(NnRequantize, MatchesReferenceOnTiesExtremesAndRandomValues) {
  constexpr int32_t n = sizeof(cfn::golden::kRequantize) / sizeof(cfn::golden::kRequantize[0]);
  for (int32_t i = 0; i < n; ++i) {
    const auto& c = cfn::golden::kRequantize[i];
    EXPECT_EQ(cfn::nn::requantize(c.acc, c.multiplier, c.shift), c.expected)
        << "case " << i << " acc " << c.acc << " multiplier " << c.multiplier << " shift " << c.shift;
  }
}

TEST(NnConv2d, NonSquareInputWith30ChannelsMatchesReference) {
  int status = -1;
  EXPECT_EQ(mismatches<ConvOdd>(status), 0);
  EXPECT_EQ(status, kOk);
}

TEST(NnConv2d, OnePixelInputPadsWithInputZeroPoint) {
  int status = -1;
  EXPECT_EQ(mismatches<ConvOnePixel>(status), 0);
  EXPECT_EQ(status, kOk);
}

TEST(NnConv2d, FiveByFiveStrideOneMatchesReference) {
  int status = -1;
  EXPECT_EQ(mismatches<Conv5x5Stride1>(status), 0);
  EXPECT_EQ(status, kOk);
}

TEST(NnConv2d, PointwiseKernelMatchesReference) {
  int status = -1;
  EXPECT_EQ(mismatches<ConvPointwise>(status), 0);
  EXPECT_EQ(status, kOk);
}

TEST(NnDense, SaturatingInputsHugeBiasAndLeftShiftsMatchReference) {
  int status = -1;
  EXPECT_EQ(mismatches<DenseSaturating>(status), 0);
  EXPECT_EQ(status, kOk);
}

TEST(NnDense, PlainLayerWithoutReluMatchesReference) {
  int status = -1;
  EXPECT_EQ(mismatches<DensePlain>(status), 0);
  EXPECT_EQ(status, kOk);
}

namespace net = cfn::golden::cfn_network;

constexpr int32_t kIn = cfn::spec::cfn_net::kInputs;
constexpr int32_t kOut = cfn::spec::kStickValues;
static_assert(sizeof(net::kInputQuantization) / sizeof(int32_t) == 3 * kIn, "one {zp, multiplier, shift} per input");

constexpr std::array<cfn::nn::InputQuantization, kIn> make_golden_inputs() {
  std::array<cfn::nn::InputQuantization, kIn> a{};
  for (int32_t i = 0; i < kIn; ++i) {
    a[static_cast<std::size_t>(i)] = {net::kInputQuantization[3 * i], net::kInputQuantization[3 * i + 1],
                                      net::kInputQuantization[3 * i + 2]};
  }
  return a;
}
constexpr std::array<cfn::nn::InputQuantization, kIn> kGoldenInputs = make_golden_inputs();

cfn::nn::CfnModel golden_cfn_model() {
  return cfn::nn::CfnModel{
      {{
          {net::kWeights0, net::kBias0, net::kMultiplier0, net::kShift0, net::kZeroPoints[0], net::kZeroPoints[1]},
          {net::kWeights1, net::kBias1, net::kMultiplier1, net::kShift1, net::kZeroPoints[1], net::kZeroPoints[2]},
          {net::kWeights2, net::kBias2, net::kMultiplier2, net::kShift2, net::kZeroPoints[2], net::kZeroPoints[3]},
          {net::kWeights3, net::kBias3, net::kMultiplier3, net::kShift3, net::kZeroPoints[3], net::kZeroPoints[4]},
      }},
      {net::kIo[0], net::kIo[1], net::kIo[2], net::kIo[3], net::kIo[4], net::kIo[5]},
      kGoldenInputs.data(),
      kIn,
      0,
      cfn::nn::kWeightsFormatVersion};
}

TEST(NnRunNetwork, CfnLayersThroughArenaMatchReference) {
  static_assert(net::kLayerCount == 4, "golden CFN has the spec's 4 layers");
  const cfn::nn::CfnModel model = golden_cfn_model();
  cfn::nn::ActivationArena<cfn::nn::kCfnBufferBytes> arena{};
  for (int32_t c = 0; c < net::kCaseCount; ++c) {
    int8_t out[kOut] = {0, 0, 0, 0};
    const Status s = cfn::nn::run_network(cfn::spec::cfn_net::kLayers, model.layers.data(),
                                          net::kInputInt8 + c * kIn, out, arena);
    EXPECT_EQ(static_cast<int>(s), kOk);
    for (int32_t i = 0; i < kOut; ++i) EXPECT_EQ(out[i], net::kExpectedInt8[c * kOut + i]) << "case " << c << " output " << i;
  }
}

TEST(NnCfnNet, InferQuantizesQ16InputsAndDequantizesSticksLikeReference) {
  const cfn::nn::CfnModel model = golden_cfn_model();
  cfn::nn::CfnNet cfn_net(model);
  for (int32_t c = 0; c < net::kCaseCount; ++c) {
    for (int32_t i = 0; i < kIn; ++i) {
      EXPECT_EQ(cfn::nn::quantize_q16(net::kInputQ16[c * kIn + i], model.inputs[i]), net::kInputInt8[c * kIn + i])
          << "case " << c << " input " << i;
    }
    int32_t taer[kOut] = {0, 0, 0, 0};
    EXPECT_EQ(static_cast<int>(cfn_net.infer(net::kInputQ16 + c * kIn, taer)), kOk);
    for (int32_t i = 0; i < kOut; ++i) {
      EXPECT_EQ(cfn_net.raw_output()[static_cast<std::size_t>(i)], net::kExpectedInt8[c * kOut + i]) << "case " << c;
      EXPECT_EQ(taer[i], net::kExpectedQ16[c * kOut + i]) << "case " << c << " stick " << i;
    }
  }
}

}  // namespace
