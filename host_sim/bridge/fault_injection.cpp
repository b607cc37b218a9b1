#include "host_sim/bridge/fault_injection.hpp"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace cfn::bridge {
namespace {

constexpr FaultKind kKinds[] = {FaultKind::ImuLoss, FaultKind::EstimateLoss, FaultKind::CameraLoss,
                                FaultKind::WaypointsLoss};

Fault parse_one(const std::string& item) {
  const auto at = item.find('@');
  if (at == std::string::npos) {
    throw std::invalid_argument("--inject '" + item + "': expected KIND@T (e.g. imu-loss@2.5)");
  }
  const std::string name = item.substr(0, at), time = item.substr(at + 1);
  Fault f;
  bool known = false;
  for (FaultKind k : kKinds) {
    if (name == fault_name(k)) {
      f.kind = k;
      known = true;
    }
  }
  if (!known) {
    throw std::invalid_argument("--inject '" + item + "': unknown fault '" + name +
                                "' (expected imu-loss, estimate-loss, camera-loss or waypoints-loss)");
  }
  char* end = nullptr;
  const double t_s = std::strtod(time.c_str(), &end);
  if (time.empty() || end != time.c_str() + time.size() || !std::isfinite(t_s) || t_s < 0.0 || t_s > 1.0e6) {
    throw std::invalid_argument("--inject '" + item + "': time '" + time +
                                "' is not a number of simulated seconds in [0, 1e6]");
  }
  f.at_us = static_cast<uint64_t>(std::llround(t_s * 1e6));
  return f;
}

}  // namespace

const char* fault_name(FaultKind kind) {
  switch (kind) {
    case FaultKind::ImuLoss: return "imu-loss";
    case FaultKind::EstimateLoss: return "estimate-loss";
    case FaultKind::CameraLoss: return "camera-loss";
    case FaultKind::WaypointsLoss: return "waypoints-loss";
  }
  return "?";
}

std::vector<Fault> parse_faults(const std::string& text) {
  std::vector<Fault> faults;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item.empty()) throw std::invalid_argument("--inject '" + text + "': empty fault in the list");
    faults.push_back(parse_one(item));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return faults;
}

FaultInjectingLink::FaultInjectingLink(FcLink& inner, std::vector<Fault> faults)
    : inner_(inner), faults_(std::move(faults)) {}

FcResponse FaultInjectingLink::step(const FcRequest& request) {
  FcRequest r = request;
  for (const Fault& f : faults_) {
    if (r.time_us < f.at_us) continue;
    switch (f.kind) {
      case FaultKind::ImuLoss: r.imu = false; break;
      case FaultKind::EstimateLoss: r.estimate = false; break;
      case FaultKind::CameraLoss: r.camera_frame = nullptr; break;
      case FaultKind::WaypointsLoss: r.waypoints_body.reset(); break;
    }
  }
  return inner_.step(r);
}

}  // namespace cfn::bridge
