// Pilot sticks in the TAER order of docs/architecture.md.
//   throttle (T) collective in [0, 1]
//   aileron  (A) in [-1, 1], > 0 rolls right (rotation about body +x)
//   elevator (E) in [-1, 1], > 0 pitches nose down (rotation about body +y) -> forward
//   rudder   (R) in [-1, 1], > 0 yaws left (rotation about body +z)
#pragma once

#include "firmware/core/math/fixed.hpp"

namespace cfn::ctl {

struct Sticks {
  fx::Q16 throttle;
  fx::Q16 aileron;
  fx::Q16 elevator;
  fx::Q16 rudder;
};

// Clamps every stick into its documented range.
constexpr Sticks clamp_sticks(const Sticks& s) {
  const fx::Q16 one = fx::Q16::one();
  return Sticks{fx::clamp(s.throttle, fx::Q16::zero(), one), fx::clamp(s.aileron, -one, one),
                fx::clamp(s.elevator, -one, one), fx::clamp(s.rudder, -one, one)};
}

}  // namespace cfn::ctl
