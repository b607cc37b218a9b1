// Attitude quaternions and Euler angles.
//
// A Quat is a rotation (unit quaternion w + xi + yj + zk); in the core `attitude` always rotates
// body (FLU) vectors into the world (ENU) frame. Components are fx::Q16 (resolution 1.5e-5);
// every product below accumulates in 64 bits and rounds once per component. Measured bounds
// (tests/firmware/core/math/test_quat.cpp): rotate() error <= 1e-4 * |v| (sum over the three
// components, 8000 attitudes), Euler round trip <= 2e-3 rad (sum of the three angles, |pitch| <=
// 1.4 rad). rotate() divides by the exact |q|^2, so a quaternion that is not quite unit still
// rotates without scaling the vector.
//
// Euler angles are the aerospace Z-Y-X sequence in the FLU body frame: yaw psi about world z,
// then pitch theta about the new y (positive = nose DOWN in FLU, because +y points left), then
// roll phi about body x (positive = right side down / left side up). This is exactly the sign
// convention of the TAER sticks in docs/architecture.md.
#pragma once

#include "firmware/core/math/fixed.hpp"
#include "firmware/core/math/vec3.hpp"

namespace cfn::math {

struct Quat {
  fx::Q16 w = fx::Q16::one();
  fx::Q16 x;
  fx::Q16 y;
  fx::Q16 z;

  static constexpr Quat identity() { return Quat{}; }
};

struct Euler {
  fx::Q16 roll_rad;   // in [-pi, pi]
  fx::Q16 pitch_rad;  // in [-pi/2, pi/2]
  fx::Q16 yaw_rad;    // in [-pi, pi]
};

// Hamilton product a * b (apply b first, then a).
Quat multiply(const Quat& a, const Quat& b);
constexpr Quat conjugate(const Quat& q) { return Quat{q.w, -q.x, -q.y, -q.z}; }
// Unit quaternion in the same direction; the zero quaternion returns identity. Normalising also
// picks w >= 0 so equal rotations compare equal.
Quat normalized(const Quat& q);
// q v q*: body vector -> world vector when q is the attitude.
Vec3 rotate(const Quat& q, const Vec3& v);
// q* v q: world vector -> body vector.
Vec3 rotate_inverse(const Quat& q, const Vec3& v);
Euler to_euler(const Quat& q);
Quat from_euler(const Euler& e);
// Body z axis expressed in the world frame: its z component is cos(roll) * cos(pitch).
Vec3 body_up_in_world(const Quat& q);

}  // namespace cfn::math
