// The networks the node flies with (firmware rules apply):
//  - the CFN pilot: the int8 Controller Fusion Network in the FlightController's Cfn slot;
//    input the 15 waypoint values then roll, pitch, body velocity x, y, z (Q16.16, the order of
//    shared/nn/network_spec.hpp), output the TAER sticks;
//  - perception: the int8 CNN turning the 64 x 48 camera frame into the 5 waypoints, used when
//    the ModeCommand selects WaypointSource::Perception.
// Both run on the weights compiled into firmware/weights.
#pragma once

#include "firmware/core/nn/network.hpp"
#include "firmware/core/pilot/pilot_table.hpp"

#include <cstdint>

namespace cfn::node {

struct CfnPilotState {
  explicit CfnPilotState(const nn::CfnModel& model) : net(model) {}
  nn::CfnNet net;
  std::uint32_t errors = 0;  // inferences that did not return Ok (the FC then flies PID1)
};

// The network's input vector for one pilot input (Q16.16 raw).
void cfn_inputs(const pilot::PilotInput& input, std::int32_t out[spec::cfn_net::kInputs]);

// The Cfn slot of fc::Config::pilots bound to `state`.
pilot::NetworkLink cfn_pilot_link(CfnPilotState& state);

}  // namespace cfn::node
