#include "host_sim/bridge/in_process_link.hpp"

#include "host_sim/bridge/sim_messages.hpp"

namespace cfn::bridge {

InProcessLink::InProcessLink(const fc::Config& config, const node::Networks& networks)
    : node_(std::make_unique<node::FcNode>(config, networks)) {}

FcResponse InProcessLink::step(const FcRequest& request) {
  const HostMessages m = messages_of(request, camera_frames_);
  node_->on_message(m.mode);
  node_->on_message(m.imu);
  node_->on_message(m.estimate);
  if (m.waypoints) node_->on_message(*m.waypoints);
  if (m.camera) {
    node_->on_message(*m.camera);
    ++camera_frames_;
  }
  const node::Answer& a = node_->on_clock(m.clock);
  apply(a.motors, last_);
  if (a.telemetry_due) apply(a.telemetry, last_);
  last_.failsafe_flags = a.core.failsafe_flags;
  return last_;
}

}  // namespace cfn::bridge
