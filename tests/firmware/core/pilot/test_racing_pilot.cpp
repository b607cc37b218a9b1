// Racing pilots PID1/PID2: stick signs from the conventions, target choice, speed, height,
// gravity compensation, limits, monotonicity; and the pilot table with its CFN slot.
#include <gtest/gtest.h>

#include <cstdint>

#include "firmware/core/math/quat.hpp"
#include "firmware/core/pilot/pilot_table.hpp"
#include "firmware/core/pilot/racing_pilot.hpp"
#include "tests/firmware/core/q16_testing.hpp"

using cfn::ctl::Sticks;
using cfn::fx::Q16;
using cfn::math::Euler;
using cfn::math::Quat;
using cfn::math::Vec3;
using cfn::pilot::PilotInput;
using cfn::pilot::RacingPilotGains;
using cfn::testing::kLsb;
using cfn::testing::d;

namespace {
Vec3 m(int x_milli, int y_milli, int z_milli) {
  return Vec3{Q16::from_milli(x_milli), Q16::from_milli(y_milli), Q16::from_milli(z_milli)};
}

// Five waypoints 2 m apart straight ahead, at the vehicle's height; the vehicle is level at rest.
PilotInput straight_track() {
  PilotInput in{};
  for (int i = 0; i < 5; ++i) in.waypoints_body_m[static_cast<std::size_t>(i)] = m(2000 * (i + 1), 0, 0);
  return in;
}
PilotInput track_bending(int y_milli) {
  PilotInput in = straight_track();
  for (int i = 0; i < 5; ++i) in.waypoints_body_m[static_cast<std::size_t>(i)].y = Q16::from_milli(y_milli * (i + 1));
  return in;
}
Sticks pid1(const PilotInput& in) { return cfn::pilot::fly_racing_pilot(cfn::pilot::default_pid1_gains(), in); }
Sticks pid2(const PilotInput& in) { return cfn::pilot::fly_racing_pilot(cfn::pilot::default_pid2_gains(), in); }
}  // namespace

TEST(RacingPilot, TargetLeftYawsLeftAndBanksLeft) {
  // Target left (+y): yaw left (R > 0) and bank left (A < 0, i.e. negative roll) so the thrust
  // tilts toward +y.
  const PilotInput in = track_bending(1000);
  for (const Sticks s : {pid1(in), pid2(in)}) {
    EXPECT_GT(s.rudder, Q16::zero());
    EXPECT_LT(s.aileron, Q16::zero());
  }
}

TEST(RacingPilot, TargetRightYawsRightAndBanksRight) {
  const PilotInput in = track_bending(-1000);
  for (const Sticks s : {pid1(in), pid2(in)}) {
    EXPECT_LT(s.rudder, Q16::zero());
    EXPECT_GT(s.aileron, Q16::zero());
  }
}

TEST(RacingPilot, StraightTrackFliesStraight) {
  const Sticks s = pid1(straight_track());
  EXPECT_EQ(s.rudder, Q16::zero());
  EXPECT_EQ(s.aileron, Q16::zero());
}

TEST(RacingPilot, Pid2TiltsForwardMoreThanPid1OnAStraightTrack) {
  // From rest and at 4 m/s (PID1's cruise speed) PID2 asks for more nose-down pitch.
  PilotInput in = straight_track();
  EXPECT_GT(pid2(in).elevator, pid1(in).elevator);
  EXPECT_GT(pid1(in).elevator, Q16::zero());
  in.velocity_body_m_s = m(4000, 0, 0);
  EXPECT_GT(pid2(in).elevator, pid1(in).elevator);
}

TEST(RacingPilot, HoldsItsCruiseSpeedWithTheDragFeedforward) {
  // At cruise speed only the feedforward tilt remains (it balances drag); faster than cruise
  // the pilot pitches up past it to brake.
  PilotInput in = straight_track();
  const RacingPilotGains g = cfn::pilot::default_pid1_gains();
  in.velocity_body_m_s = Vec3{g.cruise_speed_m_s, Q16::zero(), Q16::zero()};
  EXPECT_EQ(pid1(in).elevator, g.cruise_elevator);
  EXPECT_GT(g.cruise_elevator, Q16::zero());
  in.velocity_body_m_s = Vec3{g.cruise_speed_m_s + Q16::from_int(4), Q16::zero(), Q16::zero()};
  EXPECT_LT(pid1(in).elevator, Q16::zero());  // much too fast: nose up to brake
}

TEST(RacingPilot, Pid1SteersToWaypointOnePid2ToWaypointFour) {
  // Waypoint 1 lies left, waypoint 4 lies right (an S-bend): the two pilots disagree.
  PilotInput in = straight_track();
  in.waypoints_body_m[0].y = Q16::from_int(1);
  in.waypoints_body_m[3].y = -Q16::from_int(3);
  EXPECT_GT(pid1(in).rudder, Q16::zero());
  EXPECT_LT(pid2(in).rudder, Q16::zero());
}

TEST(RacingPilot, AHeadingWaypointTurnsTheNoseWhileTheTargetKeepsTheBankAndHeight) {
  // PID2's gains with the nose on waypoint 1 (left) while it steers by waypoint 4 (right, above):
  // the rudder follows waypoint 1, the aileron and the collective stay PID2's.
  PilotInput in = straight_track();
  in.waypoints_body_m[0].y = Q16::from_int(1);
  in.waypoints_body_m[3].y = -Q16::from_int(3);
  in.waypoints_body_m[3].z = Q16::one();
  RacingPilotGains g = cfn::pilot::default_pid2_gains();
  EXPECT_EQ(g.heading_waypoint, g.target_waypoint);
  const Sticks own = cfn::pilot::fly_racing_pilot(g, in);
  g.heading_waypoint = 0;
  const Sticks nose_on_one = cfn::pilot::fly_racing_pilot(g, in);
  EXPECT_LT(own.rudder, Q16::zero());
  EXPECT_GT(nose_on_one.rudder, Q16::zero());
  EXPECT_EQ(nose_on_one.rudder, pid1(in).rudder);  // same heading gain, same waypoint
  EXPECT_EQ(nose_on_one.aileron, own.aileron);
  EXPECT_EQ(nose_on_one.throttle, own.throttle);
  EXPECT_EQ(nose_on_one.elevator, own.elevator);
}

TEST(RacingPilot, SidewaysDriftIsCounteredWithBank) {
  // Drifting left (+y) on a straight track: bank right (A > 0) to stop it.
  PilotInput in = straight_track();
  in.velocity_body_m_s = m(3000, 1000, 0);
  EXPECT_GT(pid1(in).aileron, Q16::zero());
}

TEST(RacingPilot, CollectiveFollowsTargetHeightAndClimbRate) {
  const RacingPilotGains g = cfn::pilot::default_pid1_gains();
  PilotInput in = straight_track();
  EXPECT_EQ(pid1(in).throttle, g.hover_throttle);
  in.waypoints_body_m[0].z = Q16::one();  // target 1 m above
  EXPECT_GT(pid1(in).throttle, g.hover_throttle);
  in = straight_track();
  in.velocity_body_m_s = m(0, 0, 1000);  // climbing 1 m/s
  EXPECT_LT(pid1(in).throttle, g.hover_throttle);
}

TEST(RacingPilot, TiltRaisesCollectiveForGravity) {
  PilotInput in = straight_track();
  const Q16 level = pid1(in).throttle;
  in.attitude = cfn::math::from_euler(Euler{Q16::from_milli(500), Q16::zero(), Q16::zero()});
  // Target kept at the vehicle's height in the world: rotate a level waypoint into the body.
  in.waypoints_body_m[0] = cfn::math::rotate_inverse(in.attitude, m(2000, 0, 0));
  const double expected = d(level) / (0.877582561890373);  // cos(0.5)
  EXPECT_NEAR(d(pid1(in).throttle), expected, 2e-3);
}

TEST(RacingPilot, SticksStayInTheirRanges) {
  PilotInput in = straight_track();
  in.waypoints_body_m[0] = m(-1000, 30000, 30000);  // far left, above, behind
  in.velocity_body_m_s = m(-30000, -30000, -30000);
  const Sticks s = pid1(in);
  EXPECT_LE(s.throttle, Q16::one());
  EXPECT_GE(s.throttle, Q16::zero());
  EXPECT_LE(s.rudder, Q16::one());
  EXPECT_GE(s.aileron, -Q16::one());
  EXPECT_LE(s.elevator, Q16::one());
}

TEST(RacingPilot, RudderIsMonotoneInTargetOffset) {
  Q16 previous = -Q16::one();
  for (int y = -5000; y <= 5000; y += 100) {
    const Sticks s = pid1(track_bending(y));
    EXPECT_GE(s.rudder, previous) << "at y (mm) " << y;
    previous = s.rudder;
  }
}

namespace {
int g_network_calls = 0;
cfn::pilot::PilotStatus fake_network(void* network, const PilotInput&, Sticks& sticks) {
  ++g_network_calls;
  const int* value = static_cast<const int*>(network);
  sticks = Sticks{Q16::from_int(*value), Q16::zero(), Q16::zero(), Q16::zero()};  // over-range T
  return cfn::pilot::PilotStatus::Ok;
}
}  // namespace

TEST(PilotTable, TableEntriesFlyTheirGains) {
  const cfn::pilot::PilotBank bank;
  const PilotInput in = track_bending(500);
  Sticks s{};
  EXPECT_EQ(cfn::pilot::pilot_for(cfn::pilot::PilotId::Pid2)(bank, in, s), cfn::pilot::PilotStatus::Ok);
  EXPECT_EQ(s.elevator, pid2(in).elevator);
  EXPECT_EQ(cfn::pilot::pilot_for(cfn::pilot::PilotId::Pid1)(bank, in, s), cfn::pilot::PilotStatus::Ok);
  EXPECT_EQ(s.elevator, pid1(in).elevator);
}

TEST(PilotTable, CfnSlotIsUnavailableUntilLinked) {
  cfn::pilot::PilotBank bank;
  Sticks s{Q16::one(), Q16::one(), Q16::one(), Q16::one()};
  EXPECT_EQ(cfn::pilot::pilot_for(cfn::pilot::PilotId::Cfn)(bank, straight_track(), s),
            cfn::pilot::PilotStatus::Unavailable);
  EXPECT_EQ(s.throttle, Q16::one());  // untouched
  int network_state = 7;
  bank.cfn = cfn::pilot::NetworkLink{fake_network, &network_state};
  g_network_calls = 0;
  EXPECT_EQ(cfn::pilot::pilot_for(cfn::pilot::PilotId::Cfn)(bank, straight_track(), s), cfn::pilot::PilotStatus::Ok);
  EXPECT_EQ(g_network_calls, 1);
  EXPECT_EQ(s.throttle, Q16::one());  // the network's T of 7 is clamped to 1
}
