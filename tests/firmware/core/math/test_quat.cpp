// Quaternions: rotation against a double reference, Euler round trips, normalisation, signs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "firmware/core/math/quat.hpp"
#include "firmware/core/math/vec3.hpp"
#include "tests/firmware/core/q16_testing.hpp"

using cfn::fx::Q16;
using cfn::math::Euler;
using cfn::math::Quat;
using cfn::math::Vec3;
using cfn::testing::kLsb;
using cfn::testing::d;
using cfn::testing::q;
using cfn::testing::v3;

namespace {
constexpr double kPi = 3.14159265358979323846;
Euler euler(double r, double p, double y) { return Euler{q(r), q(p), q(y)}; }

// Reference Z-Y-X rotation in double: world = Rz(yaw) Ry(pitch) Rx(roll) body.
void reference_rotate(double r, double p, double y, const double in[3], double out[3]) {
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p), cy = std::cos(y),
               sy = std::sin(y);
  const double m[3][3] = {{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
                          {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
                          {-sp, cp * sr, cp * cr}};
  for (int i = 0; i < 3; ++i) out[i] = m[i][0] * in[0] + m[i][1] * in[1] + m[i][2] * in[2];
}
}  // namespace

TEST(Quat, RotateMatchesDoubleReference) {
  // 20^3 attitudes x one 33 m/s vector: error (L1 over components) below 1e-4 * |v|, the bound
  // stated in quat.hpp; it comes from the Q16 quantisation of the quaternion components.
  double worst = 0.0;
  const double in[3] = {30.0, -12.0, 5.0};
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      for (int k = 0; k < 20; ++k) {
        const double r = -kPi + 2 * kPi * (i + 0.5) / 20, p = -1.5 + 3.0 * (j + 0.5) / 20,
                     y = -kPi + 2 * kPi * (k + 0.5) / 20;
        const Quat att = cfn::math::from_euler(euler(r, p, y));
        const Vec3 got = cfn::math::rotate(att, v3(in[0], in[1], in[2]));
        double want[3];
        reference_rotate(r, p, y, in, want);
        const double e = std::fabs(d(got.x) - want[0]) + std::fabs(d(got.y) - want[1]) + std::fabs(d(got.z) - want[2]);
        if (e > worst) worst = e;
      }
    }
  }
  const double speed = std::sqrt(in[0] * in[0] + in[1] * in[1] + in[2] * in[2]);
  EXPECT_LT(worst, 1e-4 * speed) << "worst rotate error (m/s, L1): " << worst;
}

TEST(Quat, RotateIgnoresQuaternionScale) {
  // An estimate that is not exactly unit (here 0.9 |q|) must still rotate without scaling.
  const Quat att = cfn::math::from_euler(euler(0.4, -0.3, 2.0));
  const Q16 s = Q16::from_milli(900);
  const Quat shrunk{att.w * s, att.x * s, att.y * s, att.z * s};
  const Vec3 v = v3(20.0, -5.0, 3.0);
  const Vec3 a = cfn::math::rotate(att, v);
  const Vec3 b = cfn::math::rotate(shrunk, v);
  EXPECT_NEAR(d(a.x), d(b.x), 2e-3);
  EXPECT_NEAR(d(a.y), d(b.y), 2e-3);
  EXPECT_NEAR(d(a.z), d(b.z), 2e-3);
}

TEST(Quat, RotateThenInverseIsIdentity) {
  const Quat att = cfn::math::from_euler(euler(0.4, -0.3, 2.0));
  const Vec3 v = v3(3.0, -2.0, 1.0);
  const Vec3 back = cfn::math::rotate_inverse(att, cfn::math::rotate(att, v));
  EXPECT_NEAR(d(back.x), 3.0, 2e-4);
  EXPECT_NEAR(d(back.y), -2.0, 2e-4);
  EXPECT_NEAR(d(back.z), 1.0, 2e-4);
}

TEST(Quat, EulerRoundTrip) {
  double worst = 0.0;
  for (int i = 0; i < 24; ++i) {
    for (int j = 0; j < 24; ++j) {
      for (int k = 0; k < 24; ++k) {
        const double r = -3.0 + 6.0 * i / 23, p = -1.4 + 2.8 * j / 23, y = -3.0 + 6.0 * k / 23;
        const Euler e = cfn::math::to_euler(cfn::math::from_euler(euler(r, p, y)));
        const double err = std::fabs(d(e.roll_rad) - r) + std::fabs(d(e.pitch_rad) - p) + std::fabs(d(e.yaw_rad) - y);
        if (err > worst) worst = err;
      }
    }
  }
  // |pitch| <= 1.4 rad keeps away from the gimbal singularity.
  EXPECT_LT(worst, 2e-3) << "worst Euler round-trip error (rad, L1): " << worst;
}

TEST(Quat, PositiveAnglesFollowFluSigns) {
  // Positive roll raises the left side: body +y (left) gains world +z.
  const Vec3 left = cfn::math::rotate(cfn::math::from_euler(euler(0.3, 0, 0)), v3(0, 1, 0));
  EXPECT_GT(d(left.z), 0.25);
  // Positive pitch puts the nose down: body +x gains world -z.
  const Vec3 nose = cfn::math::rotate(cfn::math::from_euler(euler(0, 0.3, 0)), v3(1, 0, 0));
  EXPECT_LT(d(nose.z), -0.25);
  // Positive yaw turns left: body +x gains world +y.
  const Vec3 fwd = cfn::math::rotate(cfn::math::from_euler(euler(0, 0, 0.3)), v3(1, 0, 0));
  EXPECT_GT(d(fwd.y), 0.25);
  // Body up in world: z is cos(roll) cos(pitch).
  const Vec3 up = cfn::math::body_up_in_world(cfn::math::from_euler(euler(0.5, 0.4, 1.0)));
  EXPECT_NEAR(d(up.z), std::cos(0.5) * std::cos(0.4), 1e-4);
}

TEST(Quat, NormalizeMakesUnitAndCanonicalSign) {
  const Quat raw{q(-2.0), q(1.0), q(-0.5), q(0.25)};
  const Quat n = cfn::math::normalized(raw);
  const double norm = std::sqrt(d(n.w) * d(n.w) + d(n.x) * d(n.x) + d(n.y) * d(n.y) + d(n.z) * d(n.z));
  EXPECT_NEAR(norm, 1.0, 3 * kLsb);
  EXPECT_GT(n.w.raw(), 0);  // -q and q are the same rotation; w >= 0 is chosen
  const double len = std::sqrt(4.0 + 1.0 + 0.25 + 0.0625);
  EXPECT_NEAR(d(n.x), -1.0 / len, kLsb);
  const Quat zero{Q16::zero(), Q16::zero(), Q16::zero(), Q16::zero()};
  EXPECT_EQ(cfn::math::normalized(zero).w, Q16::one());
}

TEST(Quat, MultiplyComposesRotations) {
  const Quat a = cfn::math::from_euler(euler(0, 0, 0.5));
  const Quat b = cfn::math::from_euler(euler(0, 0, 0.25));
  const Euler e = cfn::math::to_euler(cfn::math::multiply(a, b));
  EXPECT_NEAR(d(e.yaw_rad), 0.75, 1e-4);
  EXPECT_NEAR(d(e.roll_rad), 0.0, 1e-4);
}

TEST(Vec3, DotAndCross) {
  const Vec3 x = v3(1, 0, 0), y = v3(0, 1, 0);
  EXPECT_EQ(cfn::math::cross(x, y), v3(0, 0, 1));
  EXPECT_EQ(cfn::math::dot(v3(1, 2, 3), v3(4, -5, 6)), Q16::from_int(12));
}
