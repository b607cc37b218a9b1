// The firmware node linked into the host: the fastest way to fly, and the reference that a
// race over the bus must reproduce exactly.
#pragma once

#include "firmware/node/fc_node.hpp"
#include "host_sim/bridge/fc_link.hpp"

#include <memory>

namespace cfn::bridge {

class InProcessLink : public FcLink {
 public:
  explicit InProcessLink(const fc::Config& config = fc::Config{}, const node::Networks& networks = {});
  FcResponse step(const FcRequest& request) override;
  const node::FcNode& node() const { return *node_; }

 private:
  std::unique_ptr<node::FcNode> node_;  // large (camera buffer): keep it off the stack
  FcResponse last_{};
  uint32_t camera_frames_ = 0;
};

}  // namespace cfn::bridge
