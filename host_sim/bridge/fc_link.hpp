// The host's view of the flight controller: one lockstep exchange per firmware step.
// Two implementations fly the same race: InProcessLink (the core linked into the host) and
// BusLink (fc_sil over CAN). Both pass the firmware exactly the same integers: the host state
// is first quantized into the wire messages, and the firmware input is built from those
// messages, so a race in-process and over the bus give identical flight logs.
#pragma once

#include "shared/protocol/messages.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

namespace cfn::bridge {

struct FcRequest {
  uint64_t time_us = 0;
  uint32_t step = 0;  // firmware step counter, echoed in the answer
  bool imu = true;       // false: no Imu message this step (a fault, see fault_injection.hpp)
  bool estimate = true;  // false: no StateEstimate message this step
  Eigen::Vector3d gyro_body_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_body_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // body → world
  Eigen::Vector3d velocity_body_m_s = Eigen::Vector3d::Zero();
  std::optional<std::array<Eigen::Vector3d, 5>> waypoints_body;  // new ground truth, if any
  const std::vector<uint8_t>* camera_frame = nullptr;          // new 64×48 gray frame, if any
  proto::PilotKind pilot = proto::PilotKind::Pid1;
  proto::WaypointSource waypoint_source = proto::WaypointSource::GroundTruth;
  bool arm = false;
};

struct FcResponse {
  std::array<double, 4> motors{};  // [0, 1]
  std::array<double, 4> sticks{};  // T, A, E, R as the pilot commanded them
  int mode = 0;                  // proto::FlightMode of the latest telemetry
  uint32_t failsafe_flags = 0;   // the core's failsafe flags (firmware/core/fc) of that telemetry
};

class FcLink {
 public:
  virtual ~FcLink() = default;
  virtual FcResponse step(const FcRequest& request) = 0;
  // Called once before the first step of a race with the flight log's path (a bus link writes
  // its candump recording beside it).
  virtual void begin_run(const std::filesystem::path& flight_log) { (void)flight_log; }
};

}  // namespace cfn::bridge
