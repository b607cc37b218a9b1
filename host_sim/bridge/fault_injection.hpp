// Faults a user injects into a flight (as PX4 SITL's `failure` command does): from simulated
// time T on, the named input never reaches the firmware again.
//
//   imu-loss@T        no Imu message
//   estimate-loss@T   no StateEstimate message
//   camera-loss@T     no CameraFrame
//   waypoints-loss@T  no GroundTruthWaypoints
//
// FaultInjectingLink decorates any FcLink (in process or over the bus), so the same faults fly
// the same way on both; what the firmware made of them is in the flight log (mode, flags).
#pragma once

#include "host_sim/bridge/fc_link.hpp"

#include <string>
#include <vector>

namespace cfn::bridge {

enum class FaultKind { ImuLoss, EstimateLoss, CameraLoss, WaypointsLoss };

struct Fault {
  FaultKind kind = FaultKind::ImuLoss;
  uint64_t at_us = 0;  // simulated time from which the input is dropped
};

// "imu-loss@2.5,camera-loss@4": comma-separated KIND@T (T in simulated seconds, >= 0). Throws
// std::invalid_argument naming the bad item and what is wrong.
std::vector<Fault> parse_faults(const std::string& text);
const char* fault_name(FaultKind kind);

class FaultInjectingLink : public FcLink {
 public:
  FaultInjectingLink(FcLink& inner, std::vector<Fault> faults);
  FcResponse step(const FcRequest& request) override;
  void begin_run(const std::filesystem::path& flight_log) override { inner_.begin_run(flight_log); }

 private:
  FcLink& inner_;
  std::vector<Fault> faults_;
};

}  // namespace cfn::bridge
