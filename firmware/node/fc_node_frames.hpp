// The flight controller node at frame level: CAN frames in (Cyphal/CAN, reassembled), one core
// step per ClockTick, CAN frames out. This is everything the firmware does on the bus, so fc_sil,
// the replay tool and a real board all run this same code (freestanding, firmware rules).
//
// Per ClockTick it answers, in this order (one bus, FIFO: telemetry is in before the motors):
//   PilotTelemetry (2 frames, every kTelemetryDivider-th step number), FirmwareStatus (1 frame, on
//   the first step and whenever simulated time enters a new second: 1 Hz), MotorCommand (1 frame,
//   every step, last: the host's lockstep waits for it; its `parts` bits say which of the other
//   two this answer holds). A repeated tick (the host lost part of the answer) gets the same
//   answer again, as new transfers; a stale or incomplete tick gets none (see FcNode).
// Reception: every host subject is subscribed with a transfer-ID timeout of kTransferTimeoutUs of
// simulated time (the reassembler's clock is the latest ClockTick's time_us). Frames the
// reassembler drops (unknown subject, duplicate, bad toggle, bad CRC, ...) are counted in
// FirmwareStatus::rx_errors; transfers that fail to decode in decode_errors, and a decode error
// on a control input latches kFailsafeInvalidInput.
// Units: time in simulated microseconds; frames are CAN FD (MTU 64).
#pragma once

#include "firmware/node/fc_node.hpp"
#include "shared/protocol/cyphal_can.hpp"
#include "shared/protocol/messages.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace cfn::node {

inline constexpr std::uint32_t kTransferTimeoutUs = 100000;  // 100 ms simulated
inline constexpr std::uint64_t kStatusPeriodUs = 1000000;    // FirmwareStatus at 1 Hz
// Transfer-ID of every announce (FirmwareStatus sent outside the lockstep): fixed, so announcing
// leaves the in-run heartbeat's counter (0, 1, ... from boot) alone and a replay of the run from a
// fresh node matches; the in-run counter reaches 31 only after 31 s, long past any
// transfer-ID timeout, so no receiver takes one for a duplicate of the other.
inline constexpr std::uint8_t kAnnounceTransferId = 31;

// Frames produced by one accepted frame (only a ClockTick produces any).
struct Outbox {
  static constexpr std::size_t kCapacity = 4;  // telemetry 2 + status 1 + motors 1
  std::array<proto::Frame, kCapacity> frames{};
  std::size_t count = 0;
};

struct FrameCounters {
  std::uint32_t frames = 0;          // frames offered
  std::uint32_t transfers = 0;       // complete transfers on subscribed subjects
  std::uint32_t rx_errors = 0;       // frames dropped by the reassembler (all kinds)
  std::uint32_t not_subscribed = 0;  // of which: unknown identifiers (subjects nobody reads)
  std::uint32_t decode_errors = 0;   // transfers whose payload did not decode
};

class FcNodeFrames {
 public:
  explicit FcNodeFrames(const fc::Config& config,
                        std::uint8_t node_id = proto::kFlightControllerNodeId, const Networks& networks = {});
  FcNodeFrames(const FcNodeFrames&) = delete;
  FcNodeFrames& operator=(const FcNodeFrames&) = delete;

  // Offers one received frame. The returned outbox (valid until the next call) holds the frames
  // to send now; it is empty unless the frame completed a ClockTick.
  const Outbox& on_frame(const proto::Frame& frame);

  // The heartbeat as it would be sent now (node status plus the frame counters).
  proto::FirmwareStatus status() const;
  // Frames of a FirmwareStatus sent outside the lockstep (fc_sil's "I am here" while idle).
  const Outbox& announce();

  const FcNode& node() const { return node_; }
  // The platform's transport reports what it dropped before frames reached the node (foreign
  // senders, other groups, undecodable datagrams); carried in FirmwareStatus::bus_dropped.
  void set_bus_dropped(std::uint32_t frames) { bus_dropped_ = frames; }
  const FrameCounters& counters() const { return counters_; }
  const proto::RxCounters& rx() const { return rx_.counters(); }

 private:
  void dispatch(const proto::Transfer& t);
  void on_tick(const proto::ClockTick& tick);
  template <typename Msg>
  void publish(const Msg& msg, std::uint8_t transfer_id);

  FcNode node_;
  std::uint8_t node_id_;
  proto::Reassembler<6, 6, proto::kMaxPayloadSize> rx_;
  Outbox out_{};
  FrameCounters counters_{};
  std::uint64_t now_us_ = 0;
  bool status_sent_ = false;
  std::uint64_t last_status_second_ = 0;
  bool invalid_input_ = false;
  std::uint8_t parts_ = 0;          // MotorCommand::parts of the last step flown
  std::uint32_t bus_dropped_ = 0;   // reported by the platform's transport
  proto::TransferIdCounter tid_motors_, tid_telemetry_, tid_status_;
};

}  // namespace cfn::node
