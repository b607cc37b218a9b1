// fc_sil's loop: the firmware node (FcNodeFrames) on a host bus, stepping only on the host's
// ClockTick frames. Host code (imperative shell around the freestanding node).
//
// Wall time is used for exactly two things, never for results:
//  - announce: while no frame has arrived for kAnnounceAfterIdle, a FirmwareStatus is sent every
//    kAnnounceAfterIdle so a host that is connecting knows the firmware is listening. When the
//    firmware had been stepping and the host goes quiet like this, the node is also rebuilt
//    fresh (the next race starts from boot, as a separately started fc_sil would).
//  - watchdogs: exit_after_idle (no frame at all for that long) and host_timeout (no ClockTick
//    for that long after the first one: the host went away).
#pragma once

#include "firmware/core/fc/flight_controller.hpp"
#include "firmware/node/fc_node.hpp"
#include "transport/bus.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

namespace cfn::sil {

inline constexpr std::chrono::milliseconds kAnnounceAfterIdle{500};

struct SilOptions {
  std::uint8_t node_id = 10;
  node::Networks networks{};  // run-time weights (null: the compiled-in ones)
  std::chrono::milliseconds exit_after_idle{0};      // 0: never
  std::chrono::milliseconds host_timeout{0};         // 0: never
  fc::Config config{};
};

struct SilResult {
  std::uint64_t frames_in = 0, frames_out = 0, steps = 0, resets = 0;
  std::string reason;  // why the loop ended
};

// Runs until a watchdog fires or `stop` becomes true (checked at least every 50 ms wall).
SilResult run_sil(transport::Bus& bus, const SilOptions& options,
                  const std::atomic<bool>* stop = nullptr);

}  // namespace cfn::sil
