// The host's side of the wire: simulator state -> the messages the firmware receives, and the
// firmware's answer -> host numbers. Every link (in-process or over the bus) uses these, so the
// firmware sees the same integers whichever way it is connected.
#pragma once

#include "host_sim/bridge/fc_link.hpp"
#include "shared/protocol/messages.hpp"

#include <optional>

namespace cfn::bridge {

// double -> fx::Q16 raw: round to nearest, saturate at the int32 limits.
std::int32_t to_q16(double v);
double from_q16(std::int32_t raw);

struct HostMessages {
  proto::ModeCommand mode;
  std::optional<proto::Imu> imu;             // only when the request has it (FcRequest::imu)
  std::optional<proto::StateEstimate> estimate;
  std::optional<proto::GroundTruthWaypoints> waypoints;
  std::optional<proto::CameraFrame> camera;  // only when the request has a frame
  proto::ClockTick clock;                    // sent last: it triggers the firmware step
};

HostMessages messages_of(const FcRequest& request, uint32_t camera_frame_index);

// Fills motors (and sticks/mode when telemetry is present) of `response`.
void apply(const proto::MotorCommand& motors, FcResponse& response);
void apply(const proto::PilotTelemetry& telemetry, FcResponse& response);

}  // namespace cfn::bridge
