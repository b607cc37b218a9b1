#include "shared/protocol/messages.hpp"

namespace cfn::proto {
namespace {

// Little-endian cursor over a caller-owned buffer; the callers check the size up front.
class Writer {
 public:
  explicit Writer(std::uint8_t* out) : out_(out) {}
  void u8(std::uint8_t v) { out_[pos_++] = v; }
  void u16(std::uint16_t v) {
    for (unsigned i = 0; i < 2; ++i) u8(static_cast<std::uint8_t>(v >> (8U * i)));
  }
  void u32(std::uint32_t v) {
    for (unsigned i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(v >> (8U * i)));
  }
  void u64(std::uint64_t v) {
    for (unsigned i = 0; i < 8; ++i) u8(static_cast<std::uint8_t>(v >> (8U * i)));
  }
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  template <std::size_t N>
  void i32s(const std::array<std::int32_t, N>& v) {
    for (std::int32_t x : v) i32(x);
  }
  void points(const WaypointsQ16& p) {
    for (const Vec3Q16& v : p) i32s(v);
  }
  std::size_t size() const { return pos_; }

 private:
  std::uint8_t* out_;
  std::size_t pos_ = 0;
};

class Reader {
 public:
  explicit Reader(const std::uint8_t* in) : in_(in) {}
  std::uint8_t u8() { return in_[pos_++]; }
  std::uint16_t u16() {
    std::uint16_t v = 0;
    for (unsigned i = 0; i < 2; ++i) v = static_cast<std::uint16_t>(v | (std::uint16_t{u8()} << (8U * i)));
    return v;
  }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (unsigned i = 0; i < 4; ++i) v |= std::uint32_t{u8()} << (8U * i);
    return v;
  }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    for (unsigned i = 0; i < 8; ++i) v |= std::uint64_t{u8()} << (8U * i);
    return v;
  }
  // Two's complement reinterpretation, well defined for every bit pattern.
  std::int32_t i32() {
    const std::uint32_t u = u32();
    return u <= 0x7FFFFFFFU ? static_cast<std::int32_t>(u)
                            : -static_cast<std::int32_t>(~u) - 1;
  }
  template <std::size_t N>
  void i32s(std::array<std::int32_t, N>& v) {
    for (std::int32_t& x : v) x = i32();
  }
  void points(WaypointsQ16& p) {
    for (Vec3Q16& v : p) i32s(v);
  }

 private:
  const std::uint8_t* in_;
  std::size_t pos_ = 0;
};

bool to_mode(std::uint8_t raw, FlightMode& out) {
  if (raw > static_cast<std::uint8_t>(FlightMode::Failsafe)) return false;
  out = static_cast<FlightMode>(raw);
  return true;
}
bool to_pilot(std::uint8_t raw, PilotKind& out) {
  if (raw > static_cast<std::uint8_t>(PilotKind::Cfn)) return false;
  out = static_cast<PilotKind>(raw);
  return true;
}
bool to_source(std::uint8_t raw, WaypointSource& out) {
  if (raw > static_cast<std::uint8_t>(WaypointSource::GroundTruth)) return false;
  out = static_cast<WaypointSource>(raw);
  return true;
}

template <typename Msg>
bool fits(const std::uint8_t* out, std::size_t cap) {
  return out != nullptr && cap >= Msg::kPayloadSize;
}
template <typename Msg>
bool exact(const std::uint8_t* in, std::size_t size) {
  return in != nullptr && size == Msg::kPayloadSize;
}

}  // namespace

std::size_t encode(const ClockTick& m, std::uint8_t* out, std::size_t cap) {
  if (!fits<ClockTick>(out, cap)) return 0;
  Writer w(out);
  w.u32(m.step);
  w.u64(m.time_us);
  w.u8(m.inputs);
  return w.size();
}
bool decode(const std::uint8_t* in, std::size_t size, ClockTick& m) {
  if (!exact<ClockTick>(in, size)) return false;
  Reader r(in);
  m.step = r.u32();
  m.time_us = r.u64();
  m.inputs = r.u8();
  return (static_cast<unsigned>(m.inputs) & ~static_cast<unsigned>(kTickInputMask)) == 0U;  // unknown bits: refuse rather than guess
}

std::size_t encode(const Imu& m, std::uint8_t* out, std::size_t cap) {
  if (!fits<Imu>(out, cap)) return 0;
  Writer w(out);
  w.u32(m.step);
  w.i32s(m.gyro_q16);
  w.i32s(m.accel_q16);
  return w.size();
}
bool decode(const std::uint8_t* in, std::size_t size, Imu& m) {
  if (!exact<Imu>(in, size)) return false;
  Reader r(in);
  m.step = r.u32();
  r.i32s(m.gyro_q16);
  r.i32s(m.accel_q16);
  return true;
}

std::size_t encode(const StateEstimate& m, std::uint8_t* out, std::size_t cap) {
  if (!fits<StateEstimate>(out, cap)) return 0;
  Writer w(out);
  w.u32(m.step);
  w.i32s(m.attitude_q16);
  w.i32s(m.velocity_body_q16);
  return w.size();
}
bool decode(const std::uint8_t* in, std::size_t size, StateEstimate& m) {
  if (!exact<StateEstimate>(in, size)) return false;
  Reader r(in);
  m.step = r.u32();
  r.i32s(m.attitude_q16);
  r.i32s(m.velocity_body_q16);
  return true;
}

std::size_t encode(const GroundTruthWaypoints& m, std::uint8_t* out, std::size_t cap) {
  if (!fits<GroundTruthWaypoints>(out, cap)) return 0;
  Writer w(out);
  w.u32(m.step);
  w.points(m.points_q16);
  return w.size();
}
bool decode(const std::uint8_t* in, std::size_t size, GroundTruthWaypoints& m) {
  if (!exact<GroundTruthWaypoints>(in, size)) return false;
  Reader r(in);
  m.step = r.u32();
  r.points(m.points_q16);
  return true;
}

std::size_t encode(const CameraFrame& m, std::uint8_t* out, std::size_t cap) {
  if (!fits<CameraFrame>(out, cap)) return 0;
  Writer w(out);
  w.u32(m.step);
  w.u32(m.frame_index);
  for (std::uint8_t p : m.pixels) w.u8(p);
  return w.size();
}
bool decode(const std::uint8_t* in, std::size_t size, CameraFrame& m) {
  if (!exact<CameraFrame>(in, size)) return false;
  Reader r(in);
  m.step = r.u32();
  m.frame_index = r.u32();
  for (std::uint8_t& p : m.pixels) p = r.u8();
  return true;
}

std::size_t encode(const MotorCommand& m, std::uint8_t* out, std::size_t cap) {
  if (!fits<MotorCommand>(out, cap)) return 0;
  Writer w(out);
  w.u32(m.step_echo);
  w.i32s(m.motor_q16);
  w.u8(m.parts);
  return w.size();
}
bool decode(const std::uint8_t* in, std::size_t size, MotorCommand& m) {
  if (!exact<MotorCommand>(in, size)) return false;
  Reader r(in);
  m.step_echo = r.u32();
  r.i32s(m.motor_q16);
  m.parts = r.u8();
  return (static_cast<unsigned>(m.parts) & ~static_cast<unsigned>(kAnswerPartMask)) == 0U;
}

std::size_t encode(const PilotTelemetry& m, std::uint8_t* out, std::size_t cap) {
  if (!fits<PilotTelemetry>(out, cap)) return 0;
  Writer w(out);
  w.u32(m.step);
  w.u8(static_cast<std::uint8_t>(m.mode));
  w.u8(static_cast<std::uint8_t>(m.pilot));
  w.u8(static_cast<std::uint8_t>(m.waypoint_source));
  w.u8(m.core_flags);
  w.i32s(m.taer_q16);
  w.points(m.predicted_waypoints_q16);
  return w.size();
}
bool decode(const std::uint8_t* in, std::size_t size, PilotTelemetry& m) {
  if (!exact<PilotTelemetry>(in, size)) return false;
  Reader r(in);
  m.step = r.u32();
  if (!to_mode(r.u8(), m.mode) || !to_pilot(r.u8(), m.pilot) || !to_source(r.u8(), m.waypoint_source)) {
    return false;
  }
  m.core_flags = r.u8();
  r.i32s(m.taer_q16);
  r.points(m.predicted_waypoints_q16);
  return true;
}

std::size_t encode(const FirmwareStatus& m, std::uint8_t* out, std::size_t cap) {
  if (!fits<FirmwareStatus>(out, cap)) return 0;
  Writer w(out);
  w.u64(m.uptime_us);
  w.u8(static_cast<std::uint8_t>(m.mode));
  w.u8(static_cast<std::uint8_t>(m.pilot));
  w.u16(m.failsafe_flags);
  w.u32(m.rx_errors);
  w.u32(m.decode_errors);
  w.u32(m.missed_steps);
  w.u32(m.stale_steps);
  w.u32(m.repeated_steps);
  w.u32(m.incomplete_steps);
  w.u32(m.bus_dropped);
  return w.size();
}
bool decode(const std::uint8_t* in, std::size_t size, FirmwareStatus& m) {
  if (!exact<FirmwareStatus>(in, size)) return false;
  Reader r(in);
  m.uptime_us = r.u64();
  if (!to_mode(r.u8(), m.mode) || !to_pilot(r.u8(), m.pilot)) return false;
  m.failsafe_flags = r.u16();
  m.rx_errors = r.u32();
  m.decode_errors = r.u32();
  m.missed_steps = r.u32();
  m.stale_steps = r.u32();
  m.repeated_steps = r.u32();
  m.incomplete_steps = r.u32();
  m.bus_dropped = r.u32();
  return true;
}

std::size_t encode(const ModeCommand& m, std::uint8_t* out, std::size_t cap) {
  if (!fits<ModeCommand>(out, cap)) return 0;
  Writer w(out);
  w.u8(m.arm ? 1U : 0U);
  w.u8(static_cast<std::uint8_t>(m.pilot));
  w.u8(static_cast<std::uint8_t>(m.waypoint_source));
  w.u8(m.end_of_run ? 1U : 0U);
  w.u32(m.step);
  return w.size();
}
bool decode(const std::uint8_t* in, std::size_t size, ModeCommand& m) {
  if (!exact<ModeCommand>(in, size)) return false;
  Reader r(in);
  const std::uint8_t arm = r.u8();
  if (arm > 1U) return false;  // a command must be unambiguous
  m.arm = arm == 1U;
  if (!to_pilot(r.u8(), m.pilot) || !to_source(r.u8(), m.waypoint_source)) return false;
  const std::uint8_t end = r.u8();
  if (end > 1U) return false;
  m.end_of_run = end == 1U;
  m.step = r.u32();
  return true;
}

// ---------------------------------------------------------------------------------------------
namespace {

void print_vec(FieldSink& s, const char* name, const std::int32_t* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) s.q16(name, v[i]);
}

bool print_clock(const std::uint8_t* p, std::size_t n, FieldSink& s) {
  ClockTick m;
  if (!decode(p, n, m)) return false;
  s.integer("step", m.step);
  s.integer("time_us", static_cast<std::int64_t>(m.time_us));
  s.integer("inputs", m.inputs);
  return true;
}
bool print_imu(const std::uint8_t* p, std::size_t n, FieldSink& s) {
  Imu m;
  if (!decode(p, n, m)) return false;
  s.integer("step", m.step);
  print_vec(s, "gyro", m.gyro_q16.data(), 3);
  print_vec(s, "accel", m.accel_q16.data(), 3);
  return true;
}
bool print_estimate(const std::uint8_t* p, std::size_t n, FieldSink& s) {
  StateEstimate m;
  if (!decode(p, n, m)) return false;
  s.integer("step", m.step);
  print_vec(s, "attitude", m.attitude_q16.data(), 4);
  print_vec(s, "velocity_body", m.velocity_body_q16.data(), 3);
  return true;
}
bool print_waypoints(const std::uint8_t* p, std::size_t n, FieldSink& s) {
  GroundTruthWaypoints m;
  if (!decode(p, n, m)) return false;
  s.integer("step", m.step);
  for (const Vec3Q16& v : m.points_q16) print_vec(s, "points", v.data(), 3);
  return true;
}
bool print_camera(const std::uint8_t* p, std::size_t n, FieldSink& s) {
  CameraFrame m;
  if (!decode(p, n, m)) return false;
  s.integer("step", m.step);
  s.integer("frame_index", m.frame_index);
  s.bytes("pixels", m.pixels.data(), m.pixels.size());
  return true;
}
bool print_motors(const std::uint8_t* p, std::size_t n, FieldSink& s) {
  MotorCommand m;
  if (!decode(p, n, m)) return false;
  s.integer("step_echo", m.step_echo);
  print_vec(s, "motor", m.motor_q16.data(), 4);
  s.integer("parts", m.parts);
  return true;
}
bool print_telemetry(const std::uint8_t* p, std::size_t n, FieldSink& s) {
  PilotTelemetry m;
  if (!decode(p, n, m)) return false;
  s.integer("step", m.step);
  s.integer("mode", static_cast<std::int64_t>(m.mode));
  s.integer("pilot", static_cast<std::int64_t>(m.pilot));
  s.integer("waypoint_source", static_cast<std::int64_t>(m.waypoint_source));
  s.integer("core_flags", m.core_flags);
  print_vec(s, "taer", m.taer_q16.data(), 4);
  for (const Vec3Q16& v : m.predicted_waypoints_q16) print_vec(s, "predicted_waypoints", v.data(), 3);
  return true;
}
bool print_status(const std::uint8_t* p, std::size_t n, FieldSink& s) {
  FirmwareStatus m;
  if (!decode(p, n, m)) return false;
  s.integer("uptime_us", static_cast<std::int64_t>(m.uptime_us));
  s.integer("mode", static_cast<std::int64_t>(m.mode));
  s.integer("pilot", static_cast<std::int64_t>(m.pilot));
  s.integer("failsafe_flags", m.failsafe_flags);
  s.integer("rx_errors", m.rx_errors);
  s.integer("decode_errors", m.decode_errors);
  s.integer("missed_steps", m.missed_steps);
  s.integer("stale_steps", m.stale_steps);
  s.integer("repeated_steps", m.repeated_steps);
  s.integer("incomplete_steps", m.incomplete_steps);
  s.integer("bus_dropped", m.bus_dropped);
  return true;
}
bool print_mode(const std::uint8_t* p, std::size_t n, FieldSink& s) {
  ModeCommand m;
  if (!decode(p, n, m)) return false;
  s.integer("arm", m.arm ? 1 : 0);
  s.integer("pilot", static_cast<std::int64_t>(m.pilot));
  s.integer("waypoint_source", static_cast<std::int64_t>(m.waypoint_source));
  s.integer("end_of_run", m.end_of_run ? 1 : 0);
  s.integer("step", m.step);
  return true;
}

template <typename Msg>
constexpr CatalogEntry entry(FieldPrinter print) {
  return CatalogEntry{Msg::kSubjectId, Msg::kName, static_cast<std::uint16_t>(Msg::kPayloadSize),
                      Msg::kRateHz, Msg::kPriority, Msg::kPublisher, print};
}

constexpr std::array<CatalogEntry, kCatalogSize> kCatalog{
    entry<ClockTick>(&print_clock),
    entry<Imu>(&print_imu),
    entry<StateEstimate>(&print_estimate),
    entry<GroundTruthWaypoints>(&print_waypoints),
    entry<CameraFrame>(&print_camera),
    entry<MotorCommand>(&print_motors),
    entry<PilotTelemetry>(&print_telemetry),
    entry<FirmwareStatus>(&print_status),
    entry<ModeCommand>(&print_mode),
};

constexpr bool ascending_subjects() {
  for (std::size_t i = 1; i < kCatalog.size(); ++i) {
    if (kCatalog[i - 1].subject_id >= kCatalog[i].subject_id) return false;
  }
  return true;
}
static_assert(ascending_subjects(), "catalog subject-IDs are unique and sorted");

}  // namespace

const std::array<CatalogEntry, kCatalogSize>& catalog() { return kCatalog; }

const CatalogEntry* find_message(std::uint16_t subject_id) {
  for (const CatalogEntry& e : kCatalog) {
    if (e.subject_id == subject_id) return &e;
  }
  return nullptr;
}

}  // namespace cfn::proto
