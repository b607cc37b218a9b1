// The SIL message catalog: one POD struct per message, its codec, and the table the host tools
// use to name and print transfers. Layouts are documented in docs/protocol.md.
//
// Encoding: little-endian; physical values are fx::Q16 raw int32 (16 fractional bits: raw
// 65536 = 1.0 in the unit named by the field), so the firmware sends its own numbers unchanged.
// Every `decode` checks the exact payload size and the range of enum fields.
#pragma once

#include "shared/protocol/cyphal_can.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace cfn::proto {

constexpr std::uint8_t kHostNodeId = 1;              // host simulator / bridge
constexpr std::uint8_t kFlightControllerNodeId = 10; // fc_sil or the real flight controller

constexpr std::size_t kCameraWidth = 64;
constexpr std::size_t kCameraHeight = 48;
constexpr std::size_t kCameraPixels = kCameraWidth * kCameraHeight;  // 3072, row-major, top first
constexpr std::size_t kWaypointCount = 5;

using Vec3Q16 = std::array<std::int32_t, 3>;
using WaypointsQ16 = std::array<Vec3Q16, kWaypointCount>;

enum class FlightMode : std::uint8_t { Disarmed = 0, Armed = 1, Failsafe = 2 };
enum class PilotKind : std::uint8_t { Pid1 = 0, Pid2 = 1, Cfn = 2 };
enum class WaypointSource : std::uint8_t { Perception = 0, GroundTruth = 1 };

// Host -> FC, every firmware step: the lockstep clock.
struct ClockTick {
  static constexpr std::uint16_t kSubjectId = 100;
  static constexpr Priority kPriority = Priority::Fast;
  static constexpr std::uint16_t kRateHz = 500;
  static constexpr std::uint8_t kPublisher = kHostNodeId;
  static constexpr std::size_t kPayloadSize = 13;
  static constexpr const char* kName = "ClockTick";
  std::uint32_t step = 0;      // firmware step counter
  std::uint64_t time_us = 0;   // simulated time, microseconds
  std::uint8_t inputs = 0;     // kTickHas* bits: the messages the host sent for this step (each
                               // carries this step number); the firmware steps only once it holds
                               // all of them, so a lost or late input is re-sent, never skipped
};

// Bits of ClockTick::inputs.
constexpr std::uint8_t kTickHasImu = 1U << 0;
constexpr std::uint8_t kTickHasEstimate = 1U << 1;
constexpr std::uint8_t kTickHasWaypoints = 1U << 2;
constexpr std::uint8_t kTickHasCamera = 1U << 3;
constexpr std::uint8_t kTickHasMode = 1U << 4;
constexpr std::uint8_t kTickInputMask = 0x1FU;

// Host -> FC, every firmware step: body-frame (FLU) rates and specific force.
struct Imu {
  static constexpr std::uint16_t kSubjectId = 110;
  static constexpr Priority kPriority = Priority::High;
  static constexpr std::uint16_t kRateHz = 500;
  static constexpr std::uint8_t kPublisher = kHostNodeId;
  static constexpr std::size_t kPayloadSize = 28;
  static constexpr const char* kName = "Imu";
  std::uint32_t step = 0;
  Vec3Q16 gyro_q16{};    // rad/s
  Vec3Q16 accel_q16{};   // m/s^2, specific force
};

// Host -> FC, every firmware step: attitude (body -> world, ENU/FLU) and body velocity.
struct StateEstimate {
  static constexpr std::uint16_t kSubjectId = 111;
  static constexpr Priority kPriority = Priority::High;
  static constexpr std::uint16_t kRateHz = 500;
  static constexpr std::uint8_t kPublisher = kHostNodeId;
  static constexpr std::size_t kPayloadSize = 32;
  static constexpr const char* kName = "StateEstimate";
  std::uint32_t step = 0;
  std::array<std::int32_t, 4> attitude_q16{};  // unit quaternion w, x, y, z
  Vec3Q16 velocity_body_q16{};                 // m/s in the body frame
};

// Host -> FC, with each camera frame: 5 centerline points ahead, body frame (ground-truth pilot).
struct GroundTruthWaypoints {
  static constexpr std::uint16_t kSubjectId = 120;
  static constexpr Priority kPriority = Priority::Nominal;
  static constexpr std::uint16_t kRateHz = 60;
  static constexpr std::uint8_t kPublisher = kHostNodeId;
  static constexpr std::size_t kPayloadSize = 64;
  static constexpr const char* kName = "GroundTruthWaypoints";
  std::uint32_t step = 0;
  WaypointsQ16 points_q16{};  // metres, body frame
};

// Host -> FC, 60 Hz: the 64x48 8-bit gray camera image (multi-frame transfer).
struct CameraFrame {
  static constexpr std::uint16_t kSubjectId = 130;
  static constexpr Priority kPriority = Priority::Low;
  static constexpr std::uint16_t kRateHz = 60;
  static constexpr std::uint8_t kPublisher = kHostNodeId;
  static constexpr std::size_t kPayloadSize = 8 + kCameraPixels;
  static constexpr const char* kName = "CameraFrame";
  std::uint32_t step = 0;         // firmware step at which the image was taken
  std::uint32_t frame_index = 0;  // k: taken at floor(k * 1e6 / 60) us
  std::array<std::uint8_t, kCameraPixels> pixels{};
};

// FC -> host, every firmware step: the four motor commands in [0, 1] (quad-X order).
struct MotorCommand {
  static constexpr std::uint16_t kSubjectId = 200;
  static constexpr Priority kPriority = Priority::Fast;
  static constexpr std::uint16_t kRateHz = 500;
  static constexpr std::uint8_t kPublisher = kFlightControllerNodeId;
  static constexpr std::size_t kPayloadSize = 21;
  static constexpr const char* kName = "MotorCommand";
  std::uint32_t step_echo = 0;               // the ClockTick step these commands answer
  std::array<std::int32_t, 4> motor_q16{};   // 0 front-left, 1 front-right, 2 rear-right, 3 rear-left
  std::uint8_t parts = 0;                    // kAnswerHas* bits: what else this step's answer holds
                                             // (sent before this frame), so the host knows when
                                             // it has the whole answer
};

// Bits of MotorCommand::parts.
constexpr std::uint8_t kAnswerHasTelemetry = 1U << 0;
constexpr std::uint8_t kAnswerHasStatus = 1U << 1;
constexpr std::uint8_t kAnswerPartMask = 0x03U;

// FC -> host, 100 Hz: what the pilot is doing (for logs and plots).
struct PilotTelemetry {
  static constexpr std::uint16_t kSubjectId = 210;
  static constexpr Priority kPriority = Priority::Slow;
  static constexpr std::uint16_t kRateHz = 100;
  static constexpr std::uint8_t kPublisher = kFlightControllerNodeId;
  static constexpr std::size_t kPayloadSize = 84;
  static constexpr const char* kName = "PilotTelemetry";
  std::uint32_t step = 0;
  FlightMode mode = FlightMode::Disarmed;
  PilotKind pilot = PilotKind::Pid1;
  WaypointSource waypoint_source = WaypointSource::Perception;
  std::uint8_t core_flags = 0;             // the core's failsafe flags (firmware/core/fc bits 0-7)
  std::array<std::int32_t, 4> taer_q16{};  // T in [0,1]; A, E, R in [-1,1]
  WaypointsQ16 predicted_waypoints_q16{};  // metres, body frame (from perception or ground truth)
};

// FC -> host, 1 Hz: heartbeat and health.
struct FirmwareStatus {
  static constexpr std::uint16_t kSubjectId = 220;
  static constexpr Priority kPriority = Priority::Slow;
  static constexpr std::uint16_t kRateHz = 1;
  static constexpr std::uint8_t kPublisher = kFlightControllerNodeId;
  static constexpr std::size_t kPayloadSize = 40;
  static constexpr const char* kName = "FirmwareStatus";
  std::uint64_t uptime_us = 0;           // simulated time since boot
  FlightMode mode = FlightMode::Disarmed;
  PilotKind pilot = PilotKind::Pid1;
  std::uint16_t failsafe_flags = 0;      // bit set, see docs/protocol.md
  std::uint32_t rx_errors = 0;           // frames dropped by the reassembler (all kinds)
  std::uint32_t decode_errors = 0;       // transfers whose payload failed to decode
  std::uint32_t missed_steps = 0;        // clock steps skipped (step counter jumped)
  std::uint32_t stale_steps = 0;         // ClockTicks older than the last step (rejected)
  std::uint32_t repeated_steps = 0;      // ClockTicks of the last step again (answer re-sent)
  std::uint32_t incomplete_steps = 0;    // ClockTicks that arrived before all their inputs
  std::uint32_t bus_dropped = 0;         // frames the node's transport dropped (foreign,
                                         // other group, malformed); 0 where it has none
};

// Host -> FC, on change (budgeted at 1 Hz): arm/disarm and choose the pilot.
struct ModeCommand {
  static constexpr std::uint16_t kSubjectId = 300;
  static constexpr Priority kPriority = Priority::High;
  static constexpr std::uint16_t kRateHz = 1;
  static constexpr std::uint8_t kPublisher = kHostNodeId;
  static constexpr std::size_t kPayloadSize = 8;
  static constexpr const char* kName = "ModeCommand";
  bool arm = false;
  PilotKind pilot = PilotKind::Pid1;
  WaypointSource waypoint_source = WaypointSource::Perception;
  bool end_of_run = false;     // the host's run is over (fc_sil exits at once)
  std::uint32_t step = 0;      // the step from which this mode applies
};

// Failsafe flag bits of FirmwareStatus::failsafe_flags.
constexpr std::uint16_t kFailsafeClockLost = 1U << 0;      // no ClockTick for too long
constexpr std::uint16_t kFailsafeCameraStale = 1U << 1;    // no camera frame for too long
constexpr std::uint16_t kFailsafeEstimateLost = 1U << 2;   // no state estimate for too long
constexpr std::uint16_t kFailsafeInvalidInput = 1U << 3;   // decode errors on control inputs

// Codecs: encode returns the payload size written, or 0 if `cap` is too small.
// decode returns false (and leaves `msg` unspecified) if `size` is not exactly kPayloadSize or
// an enum field is out of range.
std::size_t encode(const ClockTick& msg, std::uint8_t* out, std::size_t cap);
std::size_t encode(const Imu& msg, std::uint8_t* out, std::size_t cap);
std::size_t encode(const StateEstimate& msg, std::uint8_t* out, std::size_t cap);
std::size_t encode(const GroundTruthWaypoints& msg, std::uint8_t* out, std::size_t cap);
std::size_t encode(const CameraFrame& msg, std::uint8_t* out, std::size_t cap);
std::size_t encode(const MotorCommand& msg, std::uint8_t* out, std::size_t cap);
std::size_t encode(const PilotTelemetry& msg, std::uint8_t* out, std::size_t cap);
std::size_t encode(const FirmwareStatus& msg, std::uint8_t* out, std::size_t cap);
std::size_t encode(const ModeCommand& msg, std::uint8_t* out, std::size_t cap);
bool decode(const std::uint8_t* in, std::size_t size, ClockTick& msg);
bool decode(const std::uint8_t* in, std::size_t size, Imu& msg);
bool decode(const std::uint8_t* in, std::size_t size, StateEstimate& msg);
bool decode(const std::uint8_t* in, std::size_t size, GroundTruthWaypoints& msg);
bool decode(const std::uint8_t* in, std::size_t size, CameraFrame& msg);
bool decode(const std::uint8_t* in, std::size_t size, MotorCommand& msg);
bool decode(const std::uint8_t* in, std::size_t size, PilotTelemetry& msg);
bool decode(const std::uint8_t* in, std::size_t size, FirmwareStatus& msg);
bool decode(const std::uint8_t* in, std::size_t size, ModeCommand& msg);

// Largest payload in the catalog (the camera frame); a receive buffer of this size fits all.
constexpr std::size_t kMaxPayloadSize = CameraFrame::kPayloadSize;

// ---------------------------------------------------------------------------------------------
// Catalog

// Receives the decoded fields of one message, in wire order (host decoder, logs).
class FieldSink {
 public:
  virtual void integer(const char* name, std::int64_t value) = 0;
  virtual void q16(const char* name, std::int32_t raw) = 0;  // print as raw / 65536
  virtual void bytes(const char* name, const std::uint8_t* data, std::size_t size) = 0;

 protected:
  ~FieldSink() = default;  // not deleted through this interface (no heap in the firmware)
};

// Decodes `payload` and reports its fields to `sink`; false if the payload does not decode.
using FieldPrinter = bool (*)(const std::uint8_t* payload, std::size_t size, FieldSink& sink);

struct CatalogEntry {
  std::uint16_t subject_id;
  const char* name;
  std::uint16_t payload_size;
  std::uint16_t rate_hz;   // nominal publication rate
  Priority priority;
  std::uint8_t publisher_node_id;
  FieldPrinter print;
};

constexpr std::size_t kCatalogSize = 9;
// All messages, in subject-ID order.
const std::array<CatalogEntry, kCatalogSize>& catalog();
// The entry of `subject_id`, or nullptr.
const CatalogEntry* find_message(std::uint16_t subject_id);

// ---------------------------------------------------------------------------------------------
// Convenience for publishers: segment an encoded message into frames with its catalog identity.
template <typename Msg>
TransferSegmenter make_segmenter(std::uint8_t transfer_id, const std::uint8_t* payload,
                                 std::size_t payload_size, std::size_t mtu = kCanFdMaxLength,
                                 std::uint8_t source_node_id = Msg::kPublisher) {
  return TransferSegmenter(MessageId{Msg::kPriority, Msg::kSubjectId, source_node_id}, transfer_id,
                           payload, payload_size, mtu);
}

}  // namespace cfn::proto
