// The perception waypoint filter: its motion model on a straight and in a steady turn, body
// rotation between frames, the gain, the restart on a far measurement, and reset.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "firmware/core/math/quat.hpp"
#include "firmware/core/pilot/waypoint_filter.hpp"
#include "tests/firmware/core/q16_testing.hpp"

using cfn::fx::Q16;
using cfn::math::Quat;
using cfn::math::Vec3;
using cfn::pilot::WaypointFilter;
using cfn::pilot::WaypointFilterConfig;
using cfn::pilot::WaypointSet;
using cfn::testing::kLsb;
using cfn::testing::d;
using cfn::testing::q;
using cfn::testing::v3;

namespace {
constexpr double kSpacing = 2.5;
Quat yawed(double yaw) {
  return cfn::math::from_euler(cfn::math::Euler{Q16::zero(), Q16::zero(), q(yaw)});
}
WaypointFilterConfig on(double gain) {
  WaypointFilterConfig c;
  c.enabled = true;
  c.gain = q(gain);
  return c;
}
// Waypoints straight ahead along body x, `lateral` m to the left of the vehicle.
WaypointSet straight(double lateral) {
  WaypointSet w{};
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = v3(kSpacing * static_cast<double>(i + 1), lateral, 0.0);
  return w;
}
void expect_near(const WaypointSet& got, const WaypointSet& want, double tol_m) {
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(d(got[i].x), d(want[i].x), tol_m) << "waypoint " << i + 1;
    EXPECT_NEAR(d(got[i].y), d(want[i].y), tol_m) << "waypoint " << i + 1;
    EXPECT_NEAR(d(got[i].z), d(want[i].z), tol_m) << "waypoint " << i + 1;
  }
}
// 500 Hz steps for `seconds`.
void fly(WaypointFilter& f, const Quat& att, const Vec3& v_body, double seconds) {
  const int steps = static_cast<int>(std::lround(seconds * 500.0));
  for (int k = 0; k < steps; ++k) f.predict(att, v_body, 2000);
}
}  // namespace

TEST(WaypointFilter, OnAStraightTheWaypointsKeepTheirDistanceAhead) {
  WaypointFilter f(on(0.5));
  f.correct(straight(0.0), yawed(0.3));
  fly(f, yawed(0.3), v3(12.0, 0.0, 0.0), 1.0);  // 12 m flown: the local waypoints slide with the vehicle
  expect_near(f.body(yawed(0.3)), straight(0.0), 0.01);
}

TEST(WaypointFilter, SidewaysDriftMovesTheTrackTheOtherWay) {
  WaypointFilter f(on(0.5));
  f.correct(straight(0.0), Quat::identity());
  fly(f, Quat::identity(), v3(10.0, 1.0, -0.4), 0.5);  // drifting left and down
  WaypointSet want = straight(-0.5);
  for (auto& w : want) w.z = q(0.2);
  expect_near(f.body(Quat::identity()), want, 0.01);
}

TEST(WaypointFilter, InASteadyTurnTheBodyViewStaysTheSame) {
  // A circle of radius 20 m flown at 10 m/s along its tangent: the local waypoints, seen from the
  // body, do not change. Held in world axes (no motion model) they would turn by 0.125 rad in
  // the 0.25 s flown here (1.5 m at waypoint 5). 0.25 s is 15 camera frames without one.
  const double r = 20.0, v = 10.0;
  WaypointSet w{};
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double a = kSpacing * static_cast<double>(i + 1) / r;
    w[i] = v3(r * std::sin(a), r * (1.0 - std::cos(a)), 0.0);  // turning left
  }
  WaypointFilter f(on(0.5));
  f.correct(w, yawed(0.0));
  const int steps = 125;
  for (int k = 1; k <= steps; ++k) f.predict(yawed(v / r * (k - 1) * 0.002), v3(v, 0.0, 0.0), 2000);
  expect_near(f.body(yawed(v / r * steps * 0.002)), w, 0.03);  // differences for tangents: centimetres
}

TEST(WaypointFilter, ABodyRotationBetweenFramesTurnsTheBodyView) {
  WaypointFilter f(on(1.0));
  f.correct(straight(0.0), yawed(0.0));
  const WaypointSet got = f.body(yawed(0.2));  // yawed 0.2 rad left, at rest: the track is now to the right
  for (std::size_t i = 0; i < got.size(); ++i) {
    const double dist = kSpacing * static_cast<double>(i + 1);
    EXPECT_NEAR(d(got[i].x), dist * std::cos(0.2), 2e-3);
    EXPECT_NEAR(d(got[i].y), -dist * std::sin(0.2), 2e-3);
  }
}

TEST(WaypointFilter, EachFrameMovesTheEstimateByTheGain) {
  WaypointFilter f(on(0.25));
  EXPECT_FALSE(f.has_estimate());
  EXPECT_TRUE(f.correct(straight(0.0), Quat::identity()));  // the first frame starts it
  EXPECT_TRUE(f.has_estimate());
  EXPECT_FALSE(f.correct(straight(0.8), Quat::identity()));
  expect_near(f.body(Quat::identity()), straight(0.2), 1e-3);
  EXPECT_FALSE(f.correct(straight(0.8), Quat::identity()));
  expect_near(f.body(Quat::identity()), straight(0.35), 1e-3);

  WaypointFilter newest(on(1.0));
  newest.correct(straight(0.0), Quat::identity());
  newest.correct(straight(0.8), Quat::identity());
  expect_near(newest.body(Quat::identity()), straight(0.8), 1e-4);
}

TEST(WaypointFilter, AFarFrameRestartsTheEstimateAndResetForgetsIt) {
  WaypointFilter f(on(0.25));
  f.correct(straight(0.0), Quat::identity());
  EXPECT_TRUE(f.correct(straight(2.5), Quat::identity()));  // 2.5 m away (> 2 m): put back on the track
  expect_near(f.body(Quat::identity()), straight(2.5), 1e-4);
  f.reset();
  EXPECT_FALSE(f.has_estimate());
  fly(f, Quat::identity(), v3(5.0, 3.0, 0.0), 0.1);  // no estimate: nothing to move
  EXPECT_TRUE(f.correct(straight(-0.4), Quat::identity()));
  expect_near(f.body(Quat::identity()), straight(-0.4), 1e-4);
}
