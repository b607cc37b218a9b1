// The node flies the networks compiled into firmware/weights: the CFN in the Cfn slot, and
// perception turning camera frames into waypoints. Runs on the host and under QEMU.
#include "firmware/node/fc_node.hpp"
#include "firmware/weights/cfn_weights.h"
#include "firmware/weights/perception_weights.h"

#include <gtest/gtest.h>

#include <cstdint>

namespace {

using cfn::fx::Q16;
namespace proto = cfn::proto;

constexpr std::int32_t kOne = 65536;

proto::ModeCommand mode(proto::PilotKind pilot, proto::WaypointSource source) {
  proto::ModeCommand m;
  m.arm = true;
  m.pilot = pilot;
  m.waypoint_source = source;
  return m;
}

// A vehicle at 3 m/s forward, slightly rolled, with waypoints curving left and climbing.
void send_state(cfn::node::FcNode& node, std::uint32_t step) {
  proto::Imu imu;
  imu.step = step;
  imu.accel_q16 = {0, 0, 9 * kOne};
  node.on_message(imu);
  proto::StateEstimate est;
  est.step = step;
  est.attitude_q16 = {65470, 2600, 0, 0};  // about 4.5 deg of roll
  est.velocity_body_q16 = {3 * kOne, kOne / 4, 0};
  node.on_message(est);
}

proto::GroundTruthWaypoints curve(std::uint32_t step) {
  proto::GroundTruthWaypoints w;
  w.step = step;
  for (std::int32_t i = 0; i < 5; ++i)
    w.points_q16[static_cast<std::size_t>(i)] = {(i + 1) * 5 * kOne / 2, i * i * kOne / 4, i * kOne / 8};
  return w;
}

}  // namespace

TEST(FcNodeNetworks, CfnModeFliesTheInt8NetworkAndDoesNotFallBack) {
  static cfn::node::FcNode node(cfn::fc::Config{});
  node.on_message(mode(proto::PilotKind::Cfn, proto::WaypointSource::GroundTruth));
  send_state(node, 0);
  const proto::GroundTruthWaypoints w = curve(0);
  node.on_message(w);
  proto::ClockTick tick;
  const cfn::node::Answer* a_ptr = node.on_clock(tick);
  ASSERT_NE(a_ptr, nullptr);
  const cfn::node::Answer& a = *a_ptr;

  EXPECT_EQ(static_cast<int>(a.core.mode_active), static_cast<int>(cfn::fc::Mode::Cfn));
  EXPECT_EQ(a.core.failsafe_flags & cfn::fc::kFlagCfnUnavailable, 0);
  EXPECT_EQ(a.core.cfn_fallback_count, 0u);

  // The same inference, done here by hand on the same numbers.
  cfn::pilot::PilotInput in{};
  for (std::size_t i = 0; i < 5; ++i)
    in.waypoints_body_m[i] = {Q16::from_raw(w.points_q16[i][0]), Q16::from_raw(w.points_q16[i][1]),
                              Q16::from_raw(w.points_q16[i][2])};
  in.attitude = {Q16::from_raw(65470), Q16::from_raw(2600), Q16::zero(), Q16::zero()};
  in.velocity_body_m_s = {Q16::from_int(3), Q16::from_raw(kOne / 4), Q16::zero()};
  std::int32_t inputs[cfn::spec::cfn_net::kInputs];
  cfn::node::cfn_inputs(in, inputs);
  EXPECT_EQ(inputs[15], cfn::math::to_euler(in.attitude).roll_rad.raw());
  EXPECT_GT(inputs[15], 0) << "roll comes first after the waypoints";
  EXPECT_EQ(inputs[17], 3 * kOne) << "then pitch, then body velocity x";
  static cfn::nn::CfnNet net(cfn::weights::cfn_net::kModel);
  std::int32_t taer[4];
  ASSERT_EQ(static_cast<int>(net.infer(inputs, taer)), static_cast<int>(cfn::nn::Status::Ok));
  const cfn::ctl::Sticks expected = cfn::ctl::clamp_sticks(
      {Q16::from_raw(taer[0]), Q16::from_raw(taer[1]), Q16::from_raw(taer[2]), Q16::from_raw(taer[3])});
  EXPECT_EQ(a.core.sticks.throttle.raw(), expected.throttle.raw());
  EXPECT_EQ(a.core.sticks.aileron.raw(), expected.aileron.raw());
  EXPECT_EQ(a.core.sticks.elevator.raw(), expected.elevator.raw());
  EXPECT_EQ(a.core.sticks.rudder.raw(), expected.rudder.raw());
}

TEST(FcNodeNetworks, PerceptionSourceTakesTheWaypointsFromTheCameraFrameOnly) {
  cfn::node::Networks unfiltered;  // each frame's answer as it is (the filter has its own test)
  unfiltered.perception_filter.enabled = false;
  static cfn::node::FcNode node(cfn::fc::Config{}, unfiltered);
  node.on_message(mode(proto::PilotKind::Pid1, proto::WaypointSource::Perception));
  send_state(node, 0);
  node.on_message(curve(0));  // ignored: perception is the waypoint source
  static proto::CameraFrame frame;
  for (std::size_t i = 0; i < frame.pixels.size(); ++i)
    frame.pixels[i] = static_cast<std::uint8_t>((i * 7U + (i / 64U) * 13U) & 0xFFU);
  node.on_message(frame);
  proto::ClockTick tick;
  const cfn::node::Answer* a_ptr = node.on_clock(tick);
  ASSERT_NE(a_ptr, nullptr);
  const cfn::node::Answer& a = *a_ptr;

  static cfn::nn::Perception perception(cfn::weights::perception::kModel);
  std::int32_t expected[cfn::spec::kWaypointValues];
  ASSERT_EQ(static_cast<int>(perception.infer(frame.pixels.data(), expected)),
            static_cast<int>(cfn::nn::Status::Ok));
  for (std::size_t i = 0; i < 5; ++i)
    for (std::size_t c = 0; c < 3; ++c)
      EXPECT_EQ(a.telemetry.predicted_waypoints_q16[i][c], expected[3 * i + c]) << "waypoint " << static_cast<int>(i);
  EXPECT_EQ(a.core.failsafe_flags & cfn::fc::kFlagWaypointsStale, 0);

  // Next step without a frame: the waypoints are not fresh again and stay as they were.
  send_state(node, 1);
  tick.step = 1;
  tick.time_us = 2000;
  const cfn::node::Answer* b_ptr = node.on_clock(tick);
  ASSERT_NE(b_ptr, nullptr);
  const cfn::node::Answer& b = *b_ptr;
  EXPECT_EQ(b.telemetry.predicted_waypoints_q16[0][0], expected[0]);
}

TEST(FcNodeNetworks, GroundTruthSourceIgnoresTheCameraForWaypoints) {
  static cfn::node::FcNode node(cfn::fc::Config{});
  node.on_message(mode(proto::PilotKind::Pid1, proto::WaypointSource::GroundTruth));
  send_state(node, 0);
  const proto::GroundTruthWaypoints w = curve(0);
  node.on_message(w);
  static proto::CameraFrame frame;
  node.on_message(frame);
  proto::ClockTick tick;
  const cfn::node::Answer* a_ptr = node.on_clock(tick);
  ASSERT_NE(a_ptr, nullptr);
  const cfn::node::Answer& a = *a_ptr;
  for (std::size_t i = 0; i < 5; ++i)
    EXPECT_EQ(a.telemetry.predicted_waypoints_q16[i][1], w.points_q16[i][1]);
}

namespace {

std::array<cfn::math::Vec3, 5> waypoints_of(const proto::PilotTelemetry& t) {
  std::array<cfn::math::Vec3, 5> w{};
  for (std::size_t i = 0; i < 5; ++i)
    w[i] = {Q16::from_raw(t.predicted_waypoints_q16[i][0]), Q16::from_raw(t.predicted_waypoints_q16[i][1]),
            Q16::from_raw(t.predicted_waypoints_q16[i][2])};
  return w;
}

// The network's answer for a frame, as body waypoints.
std::array<cfn::math::Vec3, 5> inferred(const proto::CameraFrame& frame) {
  static cfn::nn::Perception perception(cfn::weights::perception::kModel);
  std::int32_t w[cfn::spec::kWaypointValues];
  EXPECT_EQ(static_cast<int>(perception.infer(frame.pixels.data(), w)), static_cast<int>(cfn::nn::Status::Ok));
  std::array<cfn::math::Vec3, 5> out{};
  for (std::size_t i = 0; i < 5; ++i)
    out[i] = {Q16::from_raw(w[3 * i]), Q16::from_raw(w[3 * i + 1]), Q16::from_raw(w[3 * i + 2])};
  return out;
}

void expect_same(const std::array<cfn::math::Vec3, 5>& got, const std::array<cfn::math::Vec3, 5>& want,
                 const char* what) {
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(got[i].x.raw(), want[i].x.raw()) << what << ", waypoint " << i + 1;
    EXPECT_EQ(got[i].y.raw(), want[i].y.raw()) << what << ", waypoint " << i + 1;
    EXPECT_EQ(got[i].z.raw(), want[i].z.raw()) << what << ", waypoint " << i + 1;
  }
}

}  // namespace

TEST(FcNodeNetworks, PerceptionFilterCarriesTheWaypointsBetweenFramesThenLetsThemGoStale) {
  cfn::node::Networks networks;
  networks.perception_filter.enabled = true;
  networks.perception_filter.gain = Q16::from_ratio(1, 2);
  static cfn::node::FcNode node(cfn::fc::Config{}, networks);
  cfn::pilot::WaypointFilter by_hand(networks.perception_filter);
  const cfn::math::Quat att{Q16::from_raw(65470), Q16::from_raw(2600), Q16::zero(), Q16::zero()};  // send_state's
  const cfn::math::Vec3 vel{Q16::from_int(3), Q16::from_raw(kOne / 4), Q16::zero()};

  static proto::CameraFrame a, b;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    a.pixels[i] = static_cast<std::uint8_t>((i * 7U + (i / 64U) * 13U) & 0xFFU);
    b.pixels[i] = static_cast<std::uint8_t>((i * 5U + (i / 64U) * 11U) & 0xFFU);
  }
  const auto step = [&](std::uint32_t k, const proto::CameraFrame* frame, const proto::ModeCommand* m = nullptr) {
    if (m != nullptr) {
      proto::ModeCommand cmd = *m;
      cmd.step = k;
      node.on_message(cmd);
    }
    send_state(node, k);
    if (frame != nullptr) {
      proto::CameraFrame f = *frame;
      f.step = k;
      node.on_message(f);
    }
    proto::ClockTick tick;
    tick.step = k;
    tick.time_us = 2000U * k;
    const cfn::node::Answer* ans = node.on_clock(tick);
    EXPECT_NE(ans, nullptr) << "step " << k;
    return ans != nullptr ? *ans : cfn::node::Answer{};
  };

  const proto::ModeCommand pid1 = mode(proto::PilotKind::Pid1, proto::WaypointSource::Perception);
  cfn::node::Answer r = step(0, &a, &pid1);
  by_hand.correct(inferred(a), att);
  expect_same(waypoints_of(r.telemetry), by_hand.body(att), "the first frame");

  // Between frames the estimate moves with the vehicle (sideways 0.25 m/s: visibly, in Q16).
  const std::int32_t first_y = r.telemetry.predicted_waypoints_q16[0][1];
  r = step(1, nullptr);
  by_hand.predict(att, vel, 2000);
  expect_same(waypoints_of(r.telemetry), by_hand.body(att), "one step after the frame");
  EXPECT_NE(r.telemetry.predicted_waypoints_q16[0][1], first_y) << "not the frame's answer held: the vehicle moved";
  r = step(2, &b);
  by_hand.predict(att, vel, 2000);
  EXPECT_FALSE(by_hand.correct(inferred(b), att)) << "frame b is near enough to be blended, not restarted";
  expect_same(waypoints_of(r.telemetry), by_hand.body(att), "the second frame, blended at the gain");

  // Coasting: fresh up to the coast limit after the last frame (step 2, 4 ms), then stale.
  const std::uint32_t last_fresh = 2U + networks.perception_filter.coast_limit_us / 2000U;
  for (std::uint32_t k = 3; k <= last_fresh; ++k) {
    r = step(k, nullptr);
    by_hand.predict(att, vel, 2000);
    ASSERT_EQ(r.core.waypoints_age_us, 0U) << "step " << k;
  }
  expect_same(waypoints_of(r.telemetry), by_hand.body(att), "at the coast limit");
  r = step(last_fresh + 1U, nullptr);
  EXPECT_EQ(r.core.waypoints_age_us, 2000U) << "past the coast limit the waypoints age";

  // A new ModeCommand that changes the pilot restarts the filter: the next frame is taken whole.
  const proto::ModeCommand pid2 = mode(proto::PilotKind::Pid2, proto::WaypointSource::Perception);
  r = step(last_fresh + 2U, &a, &pid2);
  cfn::pilot::WaypointFilter restarted(networks.perception_filter);
  restarted.correct(inferred(a), att);
  expect_same(waypoints_of(r.telemetry), restarted.body(att), "after the pilot changed");
}
