#include "host_sim/eval/flight_log.hpp"

#include <charconv>
#include <cstdio>
#include <stdexcept>

namespace cfn::eval {

FlightLog::FlightLog(const std::filesystem::path& path) : path_(path) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  out_.open(path, std::ios::out | std::ios::trunc);
  if (!out_) throw std::runtime_error(path.string() + ": cannot open the flight log for writing");
  out_ << "time_s,x_m,y_m,z_m,qw,qx,qy,qz,vx_m_s,vy_m_s,vz_m_s,speed_m_s,"
          "T,A,E,R,m0,m1,m2,m3,mode,flags,on_track,event\n";
}

FlightLog::~FlightLog() {
  if (!closed_) close_incomplete("the race did not finish");
}

namespace {

// One CSV field and its comma. std::to_chars with a precision writes exactly what printf's
// %.{precision}g / %.{precision}f write, without the locale and format-string machinery
// (the log's formatting was 4 % of a ground-truth race).
char* field(char* p, char* end, double v, std::chars_format format, int precision) {
  p = std::to_chars(p, end, v, format, precision).ptr;
  *p++ = ',';
  return p;
}

template <typename Int>
char* field(char* p, char* end, Int v) {
  p = std::to_chars(p, end, v).ptr;
  *p++ = ',';
  return p;
}

}  // namespace

void FlightLog::write(const FlightLogRow& r) {
  // Each number takes at most 24 characters (%.9g of a double: sign, 9 digits, point,
  // exponent), so 24 fields fit with room to spare.
  char line[1024];
  char* const end = line + sizeof line - 1;
  const auto& p = r.position_m;
  const auto& q = r.attitude;
  const auto& v = r.velocity_world_m_s;
  // 9 significant digits keep doubles round-trippable enough for bit-level determinism checks
  // of the run, while staying readable.
  constexpr auto g = std::chars_format::general;
  char* c = field(line, end, static_cast<double>(r.time_us) * 1e-6, std::chars_format::fixed, 6);
  for (const double x : {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), v.x(), v.y(), v.z(), v.norm()})
    c = field(c, end, x, g, 9);
  for (const double x : r.sticks) c = field(c, end, x, g, 6);
  for (const double x : r.motors) c = field(c, end, x, g, 6);
  c = field(c, end, r.mode);
  c = field(c, end, r.failsafe_flags);
  c = field(c, end, r.on_track ? 1 : 0);
  out_.write(line, c - line);
  out_ << r.event << '\n';
}

void FlightLog::comment(const std::string& text) { out_ << "# " << text << '\n'; }

void FlightLog::close_complete() {
  if (closed_) return;
  out_.flush();
  out_.close();
  closed_ = true;
}

void FlightLog::close_incomplete(const std::string& reason) {
  if (closed_) return;
  out_ << "# incomplete: " << reason << '\n';
  out_.flush();
  out_.close();
  closed_ = true;
}

}  // namespace cfn::eval
