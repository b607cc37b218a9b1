// The End2End baseline in int8: trunk, state joined with its own scales, head, through the
// firmware kernels (what `cfn eval`'s end2end policy flies), bit-exact with the host integer
// reference (tools/export/int8_reference.*), including state values outside the calibration.
#include <gtest/gtest.h>

#include "host_sim/eval/policy.hpp"
#include "host_sim/learn/model.hpp"
#include "tools/export/float_forward.hpp"
#include "tools/export/int8_reference.hpp"
#include "tools/export/random_model.hpp"

#include <cmath>

namespace {

namespace ex = cfn::exporter;
namespace spec = cfn::spec;

std::vector<float> row(const std::vector<uint8_t>& frame, const std::array<float, 5>& state) {
  std::vector<float> r = ex::frame_to_float(frame);
  r.insert(r.end(), state.begin(), state.end());
  return r;
}

TEST(End2EndInt8, FirmwareKernelsMatchTheIntegerReference) {
  const auto weights = cfn::learn::make_end2end(spec::end2end::kTrunk, spec::end2end::kHead, 3).weights();
  const auto frames = ex::synthetic_frames(11, 6);
  const std::array<std::array<float, 5>, 6> states{{{0.1f, -0.2f, 8.0f, 0.5f, -0.3f},
                                                    {-0.4f, 0.3f, 2.0f, -1.0f, 0.8f},
                                                    {0.0f, 0.0f, 0.0f, 0.0f, 0.0f},
                                                    {0.3f, 0.1f, 12.0f, 2.0f, 1.0f},
                                                    {0.5f, -0.5f, 30.0f, -9.0f, 9.0f},  // outside the calibration
                                                    {-2.0f, 2.0f, -5.0f, 5.0f, -5.0f}}};
  std::vector<std::vector<float>> calib;
  for (int i = 0; i < 4; ++i) calib.push_back(row(frames[static_cast<size_t>(i)], states[static_cast<size_t>(i)]));
  const ex::QuantizedEnd2End q = ex::quantize_end2end(weights, spec::end2end::kTrunk.size(), calib);
  ASSERT_EQ(q.head.inputs.size(), static_cast<size_t>(spec::end2end::kJoined));
  // The trunk's part of the head input keeps the trunk's output quantization.
  EXPECT_EQ(q.head.inputs.front().quant.zero_point, q.trunk.output.zero_point);

  cfn::eval::End2EndInt8 net(q);
  constexpr size_t kTrunkOut = static_cast<size_t>(spec::perception::kTrunkOut);
  for (size_t f = 0; f < frames.size(); ++f) {
    std::vector<int8_t> in;
    for (uint8_t p : frames[f]) in.push_back(static_cast<int8_t>(p - 128));
    std::vector<int8_t> joined = ex::reference_network(q.trunk, in);
    ASSERT_EQ(joined.size(), kTrunkOut);
    int32_t state_q16[spec::kStateValues];
    for (int j = 0; j < spec::kStateValues; ++j) {
      state_q16[j] = static_cast<int32_t>(std::lround(double{states[f][static_cast<size_t>(j)]} * 65536.0));
      joined.push_back(ex::reference_quantize_q16(q.head, static_cast<int>(kTrunkOut) + j, state_q16[j]));
    }
    const auto expected = ex::reference_network(q.head, joined);
    int32_t taer[spec::kStickValues];
    ASSERT_EQ(static_cast<int>(net.infer(frames[f].data(), state_q16, taer)), static_cast<int>(cfn::nn::Status::Ok));
    for (size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(net.raw_output()[i], expected[i]) << "frame " << f << " stick " << i;
      EXPECT_EQ(taer[i], ex::reference_dequantize_q16(q.head, expected[i])) << "frame " << f << " stick " << i;
    }
  }
  // Between frames the trunk's output is reused: the head alone runs on the fresh state, with
  // the same answer as a full inference of that frame and state.
  int32_t s0[spec::kStateValues] = {6554, -13107, 524288, 32768, -19661};
  int32_t s1[spec::kStateValues] = {-26214, 19661, 131072, -65536, 52429};
  int32_t reused[spec::kStickValues], full[spec::kStickValues];
  cfn::eval::End2EndInt8 a(q), b(q);
  ASSERT_EQ(static_cast<int>(a.infer(frames[0].data(), s0, reused, true)), 0);
  ASSERT_EQ(static_cast<int>(a.infer(frames[1].data(), s1, reused, false)), 0);  // frame ignored: the trunk of frame 0
  ASSERT_EQ(static_cast<int>(b.infer(frames[0].data(), s1, full, true)), 0);
  for (int i = 0; i < spec::kStickValues; ++i) EXPECT_EQ(reused[i], full[i]) << "stick " << i;
}

}  // namespace
