// fc_sil's loop: the firmware node (FcNodeFrames) on a host bus, stepping only on the host's
// ClockTick frames. Host code (imperative shell around the freestanding node).
//
// One node for the life of the process: it is never rebuilt by a wall-clock rule, so a host
// paused for any length of time finds the firmware exactly where it left it. The loop ends when
// the host says the run is over (ModeCommand::end_of_run), on SIGTERM/SIGINT (`stop`), or by a
// watchdog the caller asked for.
//
// Wall time is used for exactly two things, never for results:
//  - announce: until the first step, a FirmwareStatus every kAnnounceAfterIdle while no frame
//    arrives, so a host that is connecting knows the firmware is listening.
//  - watchdogs: exit_after_idle (no frame at all for that long) and host_timeout (no ClockTick
//    for that long after the first one: the host went away).
#pragma once

#include "firmware/core/fc/flight_controller.hpp"
#include "firmware/node/fc_node.hpp"
#include "transport/bus.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <ostream>
#include <string>

namespace cfn::sil {

inline constexpr std::chrono::milliseconds kAnnounceAfterIdle{500};

struct SilOptions {
  std::uint8_t node_id = 10;
  // The recording at the firmware end: every frame as the node received it (in its order, after
  // the bus's losses) and every frame it sent, stamped with the latest step's simulated time.
  // This is what crossed the bus at this end, so `cfn can replay` reproduces the run exactly,
  // faults included. Null: no recording.
  std::ostream* record = nullptr;
  node::Networks networks{};  // run-time weights (null: the compiled-in ones)
  std::chrono::milliseconds exit_after_idle{0};      // 0: never
  std::chrono::milliseconds host_timeout{0};         // 0: never
  fc::Config config{};
};

struct SilResult {
  std::uint64_t frames_in = 0, frames_out = 0, steps = 0;
  std::string reason;  // why the loop ended
};

// Runs until a watchdog fires or `stop` becomes true (checked at least every 50 ms wall).
SilResult run_sil(transport::Bus& bus, const SilOptions& options,
                  const std::atomic<bool>* stop = nullptr);

}  // namespace cfn::sil
