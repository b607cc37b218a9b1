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
  static cfn::node::FcNode node(cfn::fc::Config{});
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
