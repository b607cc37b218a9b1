#include "firmware/node/network_pilots.hpp"

#include "firmware/core/math/quat.hpp"

namespace cfn::node {
namespace {

pilot::PilotStatus step_cfn(void* network, const pilot::PilotInput& input, ctl::Sticks& sticks) {
  auto& state = *static_cast<CfnPilotState*>(network);
  std::int32_t in[spec::cfn_net::kInputs];
  std::int32_t taer[spec::kStickValues];
  cfn_inputs(input, in);
  if (state.net.infer(in, taer) != nn::Status::Ok) {
    ++state.errors;
    return pilot::PilotStatus::Unavailable;
  }
  sticks = ctl::clamp_sticks(ctl::Sticks{fx::Q16::from_raw(taer[0]), fx::Q16::from_raw(taer[1]),
                                         fx::Q16::from_raw(taer[2]), fx::Q16::from_raw(taer[3])});
  return pilot::PilotStatus::Ok;
}

}  // namespace

void cfn_inputs(const pilot::PilotInput& input, std::int32_t out[spec::cfn_net::kInputs]) {
  static_assert(spec::cfn_net::kInputs == 3 * pilot::kWaypointCount + 5, "15 waypoint values + 5 state values");
  std::size_t k = 0;
  for (const math::Vec3& w : input.waypoints_body_m) {
    out[k++] = w.x.raw();
    out[k++] = w.y.raw();
    out[k++] = w.z.raw();
  }
  const math::Euler e = math::to_euler(input.attitude);
  out[k++] = e.roll_rad.raw();
  out[k++] = e.pitch_rad.raw();
  out[k++] = input.velocity_body_m_s.x.raw();
  out[k++] = input.velocity_body_m_s.y.raw();
  out[k++] = input.velocity_body_m_s.z.raw();
}

pilot::NetworkLink cfn_pilot_link(CfnPilotState& state) {
  return pilot::NetworkLink{&step_cfn, &state};
}

}  // namespace cfn::node
