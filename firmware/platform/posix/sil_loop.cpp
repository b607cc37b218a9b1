#include "firmware/platform/posix/sil_loop.hpp"

#include "firmware/node/fc_node_frames.hpp"
#include "transport/candump.hpp"

#include <array>
#include <memory>
#include <vector>

namespace cfn::sil {
namespace {
using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds kPoll{50};
// Received frames held for the recording while no answer goes out (a step is about 60 at most).
constexpr std::size_t kHeldFramesMax = 1024;
}  // namespace

SilResult run_sil(transport::Bus& bus, const SilOptions& opt, const std::atomic<bool>* stop) {
  SilResult result;
  // The node holds the camera buffers and reassembler (~25 kB): on the heap in the host shell.
  // One node for the whole life of the process: a pause of the host (however long) must not
  // reboot the firmware under a race that is still going (the lockstep simply waits).
  auto node = std::make_unique<node::FcNodeFrames>(opt.config, opt.node_id, opt.networks);
  bool ever_ticked = false;
  bool in_run = false;  // a frame arrived: from here on, what is sent is part of the recording
  const auto start = Clock::now();
  auto last_frame = start, last_tick = start;
  // Announce at boot, then every kAnnounceAfterIdle while no frame arrives, until the first
  // step: after that, a FirmwareStatus outside the lockstep would only confuse the host.
  auto quiet_since = start - kAnnounceAfterIdle, last_announce = quiet_since;

  std::unique_ptr<transport::CandumpWriter> recorder;
  if (opt.record != nullptr) recorder = std::make_unique<transport::CandumpWriter>(*opt.record);
  const auto stamp = [&] { return node->node().status().uptime_us; };
  // Received frames wait here, with their stamps, until the node's answer has gone out: their
  // lines are written after the send, off the lockstep's path, in the order they arrived and
  // before the answer's lines, so the file is what it would be written frame by frame.
  struct Received {
    std::uint64_t stamp_us;
    transport::CanFrame frame;
  };
  std::vector<Received> received;
  const auto write_received = [&] {
    for (const Received& r : received) recorder->write(r.stamp_us, r.frame);
    received.clear();  // keeps its capacity
  };
  // A step's answer goes to the bus in one batch (one sendmmsg on udp).
  std::array<transport::CanFrame, node::Outbox::kCapacity> batch{};
  auto send_all = [&](const node::Outbox& out) {
    for (std::size_t i = 0; i < out.count; ++i) batch[i] = transport::from_protocol(out.frames[i]);
    if (out.count > 0) bus.send_batch(batch.data(), out.count);
    result.frames_out += out.count;
    if (!recorder) return;
    // Frames that get no answer (all but a step's last) are held, up to a bound.
    if (out.count == 0 && received.size() < kHeldFramesMax) return;
    write_received();
    if (in_run)
      for (std::size_t i = 0; i < out.count; ++i) recorder->write(stamp(), batch[i]);
    if (out.count > 0) opt.record->flush();  // whole steps on disk
  };

  // Whatever arrived after the last answer is written on the way out, also when the bus throws.
  try {
    for (;;) {
      if (stop != nullptr && stop->load()) {
        result.reason = "stopped";
        break;
      }
      if (node->node().run_ended()) {
        result.reason = "the host ended the run";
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
      if (!ever_ticked && now - quiet_since >= kAnnounceAfterIdle && now - last_announce >= kAnnounceAfterIdle) {
        send_all(node->announce());
        last_announce = now;
      }

      const std::optional<transport::CanFrame> f = bus.receive(kPoll);
      if (!f) continue;
      last_frame = quiet_since = Clock::now();
      ++result.frames_in;
      // Announces (before the first frame) are not part of the run; everything after is.
      in_run = true;
      if (recorder) received.push_back({stamp(), *f});
      proto::Frame pf;
      try {
        pf = transport::to_protocol(*f);
      } catch (const transport::TransportError&) {
        continue;  // a classic/standard-ID frame is not ours; the bus counts nothing for it
      }
      const transport::BusStats bs = bus.stats();
      node->set_bus_dropped(static_cast<std::uint32_t>(bs.dropped_foreign + bs.dropped_other_group +
                                                       bs.dropped_malformed));
      const std::uint32_t steps_before = node->node().steps();
      send_all(node->on_frame(pf));
      if (node->node().steps() != steps_before) {
        ever_ticked = true;
        last_tick = last_frame;
        ++result.steps;
      }
    }
  } catch (...) {
    if (recorder) write_received();
    throw;
  }
  if (recorder) write_received();
  return result;
}

}  // namespace cfn::sil
