#include "transport/bus.hpp"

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

double parse_probability(const std::string& spec, const std::string& key, const std::string& value) {
  char* end = nullptr;
  const double p = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0') {
    throw TransportError("bus spec '" + spec + "': " + key + "='" + value + "' is not a number");
  }
  return p;
}

std::unique_ptr<Bus> open_mem(const std::string& spec) {
  std::string rest = spec.size() > 3 ? spec.substr(4) : std::string();  // after "mem:"
  std::string name = rest.substr(0, rest.find('?'));
  if (name.empty()) name = "default";
  FaultConfig faults;
  const std::size_t q = rest.find('?');
  if (q != std::string::npos) {
    std::string query = rest.substr(q + 1);
    std::size_t start = 0;
    while (start <= query.size()) {
      const std::size_t amp = query.find('&', start);
      const std::string item = query.substr(start, amp == std::string::npos ? std::string::npos : amp - start);
      const std::size_t eq = item.find('=');
      if (eq == std::string::npos) throw TransportError("bus spec '" + spec + "': '" + item + "' is not key=value");
      const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
      if (key == "seed") faults.seed = std::strtoull(value.c_str(), nullptr, 10);
      else if (key == "drop") faults.drop = parse_probability(spec, key, value);
      else if (key == "duplicate") faults.duplicate = parse_probability(spec, key, value);
      else if (key == "reorder") faults.reorder = parse_probability(spec, key, value);
      else if (key == "delay") faults.delay = parse_probability(spec, key, value);
      else if (key == "flip") faults.flip = parse_probability(spec, key, value);
      else if (key == "delay_frames") faults.delay_frames = static_cast<std::uint32_t>(std::strtoul(value.c_str(), nullptr, 10));
      else throw TransportError("bus spec '" + spec + "': unknown fault '" + key +
                                "' (seed, drop, duplicate, reorder, delay, flip, delay_frames)");
      if (amp == std::string::npos) break;
      start = amp + 1;
    }
  }
  return std::make_unique<MemBus>(MemHub::named(name), name, faults);
}

}  // namespace

std::unique_ptr<Bus> open_bus(const std::string& spec) {
  if (spec == "udp" || spec.rfind("udp://", 0) == 0) {
    return std::make_unique<UdpMulticastBus>(parse_udp_spec(spec));
  }
  if (spec.rfind("socketcan:", 0) == 0) return std::make_unique<SocketCanBus>(spec.substr(10));
  if (spec == "mem" || spec.rfind("mem:", 0) == 0) return open_mem(spec);
  throw TransportError("bus spec '" + spec +
                       "': unknown transport (use udp://GROUP:PORT, socketcan:IFACE or mem:NAME)");
}

}  // namespace cfn::transport
