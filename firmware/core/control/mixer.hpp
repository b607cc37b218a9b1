// Quad-X mixer: collective + body torque demands -> four motor commands in [0, 1].
//
// Motor order and torque signs (docs/architecture.md), x forward, seen from above:
//   0 front-left (CW)  1 front-right (CCW)  2 rear-right (CW)  3 rear-left (CCW)
//   roll  (+x torque, roll right) : + on 0, 3 (left)   - on 1, 2
//   pitch (+y torque, nose down)  : + on 2, 3 (rear)   - on 0, 1
//   yaw   (+z torque, yaw left)   : + on 0, 2 (CW)     - on 1, 3
// Demands are normalised: a torque demand of 1 changes each motor by +-1 before saturation.
//
// Saturation policy (attitude authority ahead of collective):
//   1. differential d_i = roll/pitch/yaw contributions. If their spread max(d) - min(d) exceeds 1
//      (the whole motor range), all three torques are scaled down by the same factor so the
//      spread is exactly 1: every torque keeps its sign and the torques keep their ratios.
//   2. the collective is shifted into [-min(d), 1 - max(d)] so no motor leaves [0, 1]; the
//      collective is what gives way, never the torque.
//   3. a final clamp to [0, 1] only absorbs rounding.
#pragma once

#include <array>

#include "firmware/core/math/fixed.hpp"

namespace cfn::ctl {

inline constexpr int kMotorCount = 4;
using MotorCommands = std::array<fx::Q16, kMotorCount>;

struct TorqueDemand {
  fx::Q16 roll;   // about body +x
  fx::Q16 pitch;  // about body +y
  fx::Q16 yaw;    // about body +z
};

struct MixerResult {
  MotorCommands motors;
  fx::Q16 torque_scale;       // 1 when no torque had to be reduced
  fx::Q16 collective_applied;  // collective after shifting
  bool torque_saturated;       // step 1 reduced the torques
  bool collective_shifted;     // step 2 moved the collective
};

MixerResult mix_quad_x(fx::Q16 collective, const TorqueDemand& torque);

}  // namespace cfn::ctl
