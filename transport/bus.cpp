#include "transport/bus.hpp"
#include "transport/faults.hpp"

#include "transport/mem_bus.hpp"
#include "transport/socketcan.hpp"
#include "transport/udp_multicast.hpp"

#include <cstdio>
#include <cstdlib>

namespace cfn::transport {

Bus::~Bus() = default;

bool operator==(const CanFrame& a, const CanFrame& b) {
  if (a.id != b.id || a.len != b.len || a.fd != b.fd || a.extended != b.extended) return false;
  if (a.fd && a.brs != b.brs) return false;
  for (std::size_t i = 0; i < a.len && i < a.data.size(); ++i) {
    if (a.data[i] != b.data[i]) return false;
  }
  return true;
}

void validate_frame(const CanFrame& f, const std::string& where) {
  if (f.fd ? !proto::is_valid_frame_length(f.len) : f.len > proto::kClassicMaxLength) {
    throw TransportError(where + ": frame length " + std::to_string(f.len) + " is not a valid " +
                         (f.fd ? "CAN FD length (0..8, 12, 16, 20, 24, 32, 48, 64)" : "classic CAN length (0..8)"));
  }
  if (f.id > (f.extended ? proto::kCanExtIdMask : 0x7FFU)) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%X", static_cast<unsigned>(f.id));
    throw TransportError(where + ": identifier " + hex + " does not fit " +
                         (f.extended ? "29" : "11") + " bits");
  }
}

CanFrame from_protocol(const proto::Frame& frame) {
  CanFrame f;
  f.id = frame.can_id;
  f.len = frame.size;
  f.data = frame.data;
  return f;
}

proto::Frame to_protocol(const CanFrame& f) {
  validate_frame(f, "frame");
  if (!f.extended) throw TransportError("frame: standard 11-bit identifier is not a Cyphal/CAN frame");
  proto::Frame out;
  out.can_id = f.id;
  out.size = f.len;
  out.data = f.data;
  return out;
}

namespace {

std::unique_ptr<Bus> open_mem(const std::string& spec) {
  std::string rest = spec.size() > 3 ? spec.substr(4) : std::string();  // after "mem:"
  std::string name = rest.substr(0, rest.find('?'));
  if (name.empty()) name = "default";
  const std::size_t q = rest.find('?');
  const FaultConfig faults = q == std::string::npos ? FaultConfig{} : parse_faults(spec, rest.substr(q + 1));
  return std::make_unique<MemBus>(MemHub::named(name), name, faults);
}

}  // namespace

std::unique_ptr<Bus> open_bus(const std::string& spec) {
  if (spec == "udp" || spec.rfind("udp://", 0) == 0) {
    // udp://GROUP:PORT?drop=0.01&...: the same fault model as the mem bus, on what we send.
    const std::size_t q = spec.find('?');
    auto bus = std::make_unique<UdpMulticastBus>(parse_udp_spec(spec.substr(0, q)));
    if (q == std::string::npos) return bus;
    return std::make_unique<FaultyBus>(std::move(bus), parse_faults(spec, spec.substr(q + 1)));
  }
  if (spec.rfind("socketcan:", 0) == 0) return std::make_unique<SocketCanBus>(spec.substr(10));
  if (spec == "mem" || spec.rfind("mem:", 0) == 0) return open_mem(spec);
  throw TransportError("bus spec '" + spec +
                       "': unknown transport (use udp://GROUP:PORT, socketcan:IFACE or mem:NAME)");
}

}  // namespace cfn::transport
