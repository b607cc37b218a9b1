#include "host_sim/bridge/in_process_link.hpp"

#include "host_sim/bridge/sim_messages.hpp"

namespace cfn::bridge {

InProcessLink::InProcessLink(const fc::Config& config, const node::Networks& networks)
    : node_(std::make_unique<node::FcNode>(config, networks)) {}

FcResponse InProcessLink::step(const FcRequest& request) {
  HostMessages m = messages_of(request, camera_frames_);
  m.clock.inputs = static_cast<std::uint8_t>(m.clock.inputs | proto::kTickHasMode);  // every step
  node_->on_message(m.mode);
  if (m.imu) node_->on_message(*m.imu);
  if (m.estimate) node_->on_message(*m.estimate);
  if (m.waypoints) node_->on_message(*m.waypoints);
  if (m.camera) {
    node_->on_message(*m.camera);
    ++camera_frames_;
  }
  // In process nothing is lost, so the node always holds the whole step.
  const node::Answer& a = *node_->on_clock(m.clock);
  apply(a.motors, last_);
  if (a.telemetry_due) apply(a.telemetry, last_);
  return last_;
}

}  // namespace cfn::bridge
