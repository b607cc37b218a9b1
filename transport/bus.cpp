#include "transport/bus.hpp"
#include "transport/faults.hpp"

#include "transport/mem_bus.hpp"
#include "transport/socketcan.hpp"
#include "transport/udp_multicast.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>

namespace cfn::transport {

Bus::~Bus() = default;

void Bus::send_batch(const CanFrame* frames, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) send(frames[i]);
}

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

std::int64_t parse_spin_us(const std::string& spec, const std::string& value) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(value.c_str(), &end, 10);
  if (value.empty() || *end != '\0' || errno != 0 || v < 0 || v > 1000000) {
    throw TransportError("bus spec '" + spec + "': spin_us '" + value + "' is not a whole number of microseconds in 0..1000000");
  }
  return v;
}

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
    // udp://GROUP:PORT?spin_us=N&format=F&drop=0.01&...: spin_us and format belong to the udp bus itself; the
    // other keys are the same fault model as the mem bus, on what we send.
    const std::size_t q = spec.find('?');
    UdpConfig config = parse_udp_spec(spec.substr(0, q));
    std::string fault_query;
    if (q != std::string::npos) {
      const std::string query = spec.substr(q + 1);
      std::size_t start = 0;
      for (;;) {
        const std::size_t amp = query.find('&', start);
        const std::string item = query.substr(start, amp == std::string::npos ? std::string::npos : amp - start);
        if (item.rfind("spin_us=", 0) == 0) {
          config.spin_us = parse_spin_us(spec, item.substr(8));
        } else if (item.rfind("format=", 0) == 0) {
          const std::string format = item.substr(7);
          if (format == "python-can") {
            config.format = UdpFormat::PythonCan;
          } else if (format == "cannelloni") {
            config.format = UdpFormat::Cannelloni;
          } else {
            throw TransportError("bus spec '" + spec + "': format '" + format +
                                 "' is not python-can (one frame per datagram) or cannelloni (several)");
          }
        } else {
          fault_query += (fault_query.empty() ? "" : "&") + item;
        }
        if (amp == std::string::npos) break;
        start = amp + 1;
      }
    }
    auto bus = std::make_unique<UdpMulticastBus>(config);
    if (fault_query.empty()) return bus;
    return std::make_unique<FaultyBus>(std::move(bus), parse_faults(spec, fault_query));
  }
  if (spec.rfind("socketcan:", 0) == 0) return std::make_unique<SocketCanBus>(spec.substr(10));
  if (spec == "mem" || spec.rfind("mem:", 0) == 0) return open_mem(spec);
  throw TransportError("bus spec '" + spec +
                       "': unknown transport (use udp://GROUP:PORT, socketcan:IFACE or mem:NAME)");
}

}  // namespace cfn::transport
