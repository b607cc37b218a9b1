// Post-training quantization: the Q31 multiplier + shift, min/max activation ranges that
// always contain 0, per-channel symmetric weights, int32 bias at input_scale * weight_scale.
#include <gtest/gtest.h>

#include <cmath>

#include "tools/export/float_forward.hpp"
#include "tools/export/quantizer.hpp"
#include "tools/export/random_model.hpp"

namespace {

using namespace cfn::exporter;

TEST(QuantizeMultiplier, PowersOfTwoAreExactMantissaHalf) {
  const auto half = quantize_multiplier(0.5);
  EXPECT_EQ(half.multiplier, 1 << 30);
  EXPECT_EQ(half.shift, 0);
  const auto one = quantize_multiplier(1.0);
  EXPECT_EQ(one.multiplier, 1 << 30);
  EXPECT_EQ(one.shift, 1);
  const auto eighth = quantize_multiplier(0.125);
  EXPECT_EQ(eighth.multiplier, 1 << 30);
  EXPECT_EQ(eighth.shift, -2);
}

TEST(QuantizeMultiplier, RepresentsValueWithinHalfAnLsbOfTheMantissa) {
  for (double m : {0.3, 0.0007, 1.7, 123.25, 1e-9}) {
    const auto q = quantize_multiplier(m);
    const double back = q.multiplier * std::ldexp(1.0, q.shift - 31);
    EXPECT_NEAR(back, m, m * std::ldexp(1.0, -31)) << m;
    EXPECT_GE(q.multiplier, 1 << 30) << m;
  }
}

TEST(QuantizeMultiplier, MantissaRoundingUpToOneRenormalises) {
  const auto q = quantize_multiplier(std::nextafter(1.0, 0.0));  // mantissa 0.99999... rounds to 2^31
  EXPECT_EQ(q.multiplier, 1 << 30);
  EXPECT_EQ(q.shift, 1);
}

TEST(QuantizeMultiplier, ZeroTinyAndBadValues) {
  EXPECT_EQ(quantize_multiplier(0.0).multiplier, 0);
  EXPECT_EQ(quantize_multiplier(1e-12).multiplier, 0);  // below 2^-32: flushed
  EXPECT_THROW(quantize_multiplier(-0.1), ModelError);
  EXPECT_THROW(quantize_multiplier(NAN), ModelError);
  EXPECT_THROW(quantize_multiplier(std::ldexp(1.0, 40)), ModelError);
}

TEST(ActivationQuantization, RangeIsWidenedToContainZero) {
  const auto t = activation_quantization(0.5, 2.0);  // becomes [0, 2]
  EXPECT_DOUBLE_EQ(t.scale, 2.0 / 255.0);
  EXPECT_EQ(t.zero_point, -128);
  const auto n = activation_quantization(-3.0, -1.0);  // becomes [-3, 0]
  EXPECT_EQ(n.zero_point, 127);
}

TEST(ActivationQuantization, ZeroIsExactlyRepresentable) {
  const auto t = activation_quantization(-1.3, 2.9);
  EXPECT_GE(t.zero_point, -128);
  EXPECT_LE(t.zero_point, 127);
  // real 0 -> zero point, and the range ends land within one step of -128 / 127
  EXPECT_NEAR(-1.3 / t.scale + t.zero_point, -128.0, 0.5 + 1e-9);
  EXPECT_NEAR(2.9 / t.scale + t.zero_point, 127.0, 0.5 + 1e-9);
}

TEST(ActivationQuantization, AllZeroRangeGetsUnitScale) {
  const auto t = activation_quantization(0.0, 0.0);
  EXPECT_DOUBLE_EQ(t.scale, 1.0);
  EXPECT_EQ(t.zero_point, 0);
}

cfn::learn::NetworkWeights tiny_dense() {
  cfn::learn::NetworkWeights net;
  net.name = "tiny";
  cfn::learn::LayerWeights l;
  l.kind = cfn::learn::LayerKind::Dense;
  l.in_c = 2;
  l.out_c = 2;
  l.relu = false;
  l.weights = {0.5f, -0.2f, 0.013f, 0.02f};  // channel 0 max |w| 0.5, channel 1 max 0.02
  l.bias = {0.1f, -0.3f};
  net.layers.push_back(l);
  return net;
}

// Calibration of tiny_dense: input 0 in [0.5, 1] (widened to [0, 1]), input 1 in [-1, 2].
const std::vector<std::vector<float>> kTinyCalibration{{1.0f, -1.0f}, {0.5f, 2.0f}};

TEST(Quantize, EachCalibratedInputGetsItsOwnScaleAndZeroPoint) {
  const auto q = quantize(tiny_dense(), kTinyCalibration, InputKind::Calibrated);
  ASSERT_EQ(q.inputs.size(), 2u);
  EXPECT_DOUBLE_EQ(q.inputs[0].quant.scale, 1.0 / 255.0);
  EXPECT_EQ(q.inputs[0].quant.zero_point, -128);
  EXPECT_DOUBLE_EQ(q.inputs[1].quant.scale, 3.0 / 255.0);
  EXPECT_EQ(q.inputs[1].quant.zero_point, -43);  // round(-128 + 1 / (3 / 255))
  // Layer 0 reads the int8 vector as one tensor of scale 1, zero point 0 (scales folded in).
  EXPECT_DOUBLE_EQ(q.layers[0].input.scale, 1.0);
  EXPECT_EQ(q.layers[0].input.zero_point, 0);
  const auto m = quantize_multiplier(1.0 / (65536.0 * (3.0 / 255.0)));
  EXPECT_EQ(q.inputs[1].from_q16.multiplier, m.multiplier);
  EXPECT_EQ(q.inputs[1].from_q16.shift, m.shift);
}

TEST(Quantize, LayerZeroFoldsInputScalesIntoPerChannelSymmetricWeights) {
  const auto q = quantize(tiny_dense(), kTinyCalibration, InputKind::Calibrated);
  const auto& l = q.layers[0];
  // channel 0: w * s = 0.5 / 255, -0.6 / 255 -> the largest |w * s| maps to -127
  EXPECT_EQ(l.weights[0], 106);   // 0.5 / 0.6 * 127 = 105.8
  EXPECT_EQ(l.weights[1], -127);
  // channel 1: 0.013 / 255, 0.06 / 255
  EXPECT_EQ(l.weights[2], 28);    // 0.013 / 0.06 * 127 = 27.5
  EXPECT_EQ(l.weights[3], 127);
  EXPECT_NEAR(l.weight_scale[0], 0.2 * (3.0 / 255.0) / 127, 1e-12);
  // The bias absorbs the input zero points: round(b / ws) - sum_j wq[j] * zp_j (exact integers).
  EXPECT_EQ(l.bias[0], static_cast<int32_t>(std::lround(double{0.1f} / l.weight_scale[0])) - (106 * -128 + -127 * -43));
  EXPECT_EQ(l.bias[1], static_cast<int32_t>(std::lround(double{-0.3f} / l.weight_scale[1])) - (28 * -128 + 127 * -43));
  const auto m = quantize_multiplier(l.weight_scale[1] / l.output.scale);
  EXPECT_EQ(l.multiplier[1], m.multiplier);
  EXPECT_EQ(l.shift[1], m.shift);
}

TEST(Quantize, PerInputRoundTripIsWithinHalfAStepOfEachInput) {
  const auto net = random_network("cfn", cfn::spec::cfn_net::kLayers, 5);
  const auto calib = random_cfn_inputs(5, 64);
  const auto q = quantize(net, calib, InputKind::Calibrated);
  ASSERT_EQ(q.inputs.size(), static_cast<std::size_t>(cfn::spec::cfn_net::kInputs));
  // Roll and pitch (inputs 15, 16; calibrated over about +-0.6 rad): steps well below 0.5 deg,
  // where one scale for all 20 inputs gave (15 m + 4 m) / 255 = 0.075 rad = 4.3 deg.
  EXPECT_LT(q.inputs[15].quant.scale, 0.5 * M_PI / 180);
  EXPECT_LT(q.inputs[16].quant.scale, 0.5 * M_PI / 180);
  for (const auto& x : random_cfn_inputs(6, 32)) {
    const auto qx = quantize_input(q, x);
    for (std::size_t j = 0; j < x.size(); ++j) {
      const auto& t = q.inputs[j].quant;
      const double back = t.scale * (int{qx[j]} - t.zero_point);
      if (qx[j] == -128 || qx[j] == 127) continue;  // outside the calibrated range: clamped
      EXPECT_LE(std::fabs(back - x[j]), 0.5 * t.scale + 1e-6) << "input " << j;
    }
  }
}

TEST(Quantize, CameraFrameInputIsPixelMinus128) {
  const auto net = random_network("perception", cfn::spec::perception::kLayers, 3);
  const auto frames = synthetic_frames(3, 2);
  std::vector<std::vector<float>> calib;
  for (const auto& f : frames) calib.push_back(frame_to_float(f));
  const auto q = quantize(net, calib, InputKind::CameraFrame);
  EXPECT_DOUBLE_EQ(q.input.scale, 1.0 / 255.0);
  EXPECT_EQ(q.input.zero_point, -128);
  const auto x = quantize_input(q, calib[0]);
  for (std::size_t i = 0; i < x.size(); ++i) ASSERT_EQ(int{x[i]}, int{frames[0][i]} - 128) << i;
}

TEST(Quantize, ReluLayersCalibrateToZeroPointMinus128) {
  const auto net = random_network("cfn", cfn::spec::cfn_net::kLayers, 5);
  const auto q = quantize(net, random_cfn_inputs(5, 16), InputKind::Calibrated);
  for (std::size_t i = 0; i + 1 < q.layers.size(); ++i) EXPECT_EQ(q.layers[i].output.zero_point, -128) << i;
  for (std::size_t i = 1; i < q.layers.size(); ++i) EXPECT_EQ(q.layers[i].input.zero_point, q.layers[i - 1].output.zero_point);
}

TEST(Quantize, EmptyCalibrationAndBadModelAreErrors) {
  EXPECT_THROW(quantize(tiny_dense(), {}, InputKind::Calibrated), ModelError);
  EXPECT_THROW(quantize(tiny_dense(), {{1.0f, 1.0f, 1.0f}}, InputKind::Calibrated), ModelError);  // 3 inputs, layer reads 2
  auto bad = tiny_dense();
  bad.layers[0].bias.pop_back();
  try {
    quantize(bad, {{1.0f, 1.0f}}, InputKind::Calibrated);
    FAIL() << "no error for a short bias";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("'bias'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("layer 0"), std::string::npos) << e.what();
  }
}

TEST(CheckAgainstSpec, NamesLayerAndFieldThatDiffer) {
  auto net = random_network("cfn", cfn::spec::cfn_net::kLayers, 1);
  net.layers[2].out_c = 17;
  try {
    check_against_spec(net, cfn::spec::cfn_net::kLayers);
    FAIL() << "no error for a changed layer";
  } catch (const ModelError& e) {
    // layer 2's weights no longer fit its shape: validate() names the field first
    EXPECT_NE(std::string(e.what()).find("layer 2"), std::string::npos) << e.what();
  }
  auto other = random_network("cfn", cfn::spec::cfn_net::kLayers, 1);
  other.layers[3].relu = true;
  try {
    check_against_spec(other, cfn::spec::cfn_net::kLayers);
    FAIL() << "no error for a ReLU the spec does not have";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("layer 3: field 'relu'"), std::string::npos) << e.what();
  }
}

}  // namespace
