#include "firmware/platform/posix/sil_loop.hpp"

#include "firmware/node/fc_node_frames.hpp"

#include <memory>

namespace cfn::sil {
namespace {
using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds kPoll{50};
}  // namespace

SilResult run_sil(transport::Bus& bus, const SilOptions& opt, const std::atomic<bool>* stop) {
  SilResult result;
  // The node holds the camera buffers and reassembler (~25 kB): on the heap in the host shell.
  auto node = std::make_unique<node::FcNodeFrames>(opt.config, opt.node_id, opt.networks);
  bool stepped = false;            // the current node has seen a ClockTick
  bool ever_ticked = false;
  const auto start = Clock::now();
  auto last_frame = start, last_tick = start;
  // Announce at boot, then every kAnnounceAfterIdle while no frame arrives.
  auto quiet_since = start - kAnnounceAfterIdle, last_announce = quiet_since;

  auto send_all = [&](const node::Outbox& out) {
    for (std::size_t i = 0; i < out.count; ++i) {
      bus.send(transport::from_protocol(out.frames[i]));
      ++result.frames_out;
    }
  };

  for (;;) {
    if (stop != nullptr && stop->load()) {
      result.reason = "stopped";
      break;
    }
    const auto now = Clock::now();
    if (opt.exit_after_idle.count() > 0 && now - last_frame >= opt.exit_after_idle) {
      result.reason = "no frame for " + std::to_string(opt.exit_after_idle.count()) + " ms";
      break;
    }
    if (ever_ticked && opt.host_timeout.count() > 0 && now - last_tick >= opt.host_timeout) {
      result.reason = "host went away: no ClockTick for " +
                      std::to_string(opt.host_timeout.count()) + " ms";
      break;
    }
    if (now - quiet_since >= kAnnounceAfterIdle && now - last_announce >= kAnnounceAfterIdle) {
      if (stepped) {  // the host finished (or abandoned) its run: the next one starts from boot
        node = std::make_unique<node::FcNodeFrames>(opt.config, opt.node_id, opt.networks);
        stepped = false;
        ++result.resets;
      }
      send_all(node->announce());
      last_announce = now;
    }

    const std::optional<transport::CanFrame> f = bus.receive(kPoll);
    if (!f) continue;
    last_frame = quiet_since = Clock::now();
    ++result.frames_in;
    proto::Frame pf;
    try {
      pf = transport::to_protocol(*f);
    } catch (const transport::TransportError&) {
      continue;  // a classic/standard-ID frame is not ours; the bus counts nothing for it
    }
    const std::uint32_t steps_before = node->node().steps();
    send_all(node->on_frame(pf));
    if (node->node().steps() != steps_before) {
      stepped = ever_ticked = true;
      last_tick = last_frame;
      ++result.steps;
    }
  }
  return result;
}

}  // namespace cfn::sil
