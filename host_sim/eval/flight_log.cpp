#include "host_sim/eval/flight_log.hpp"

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

void FlightLog::write(const FlightLogRow& r) {
  char line[512];
  const auto& p = r.position_m;
  const auto& q = r.attitude;
  const auto& v = r.velocity_world_m_s;
  // %.9g keeps doubles round-trippable enough for bit-level determinism checks of the run,
  // while staying readable.
  std::snprintf(line, sizeof line,
                "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,"
                "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%u,%d,",
                static_cast<double>(r.time_us) * 1e-6, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(),
                q.z(), v.x(), v.y(), v.z(), v.norm(), r.sticks[0], r.sticks[1], r.sticks[2],
                r.sticks[3], r.motors[0], r.motors[1], r.motors[2], r.motors[3], r.mode, r.failsafe_flags,
                r.on_track ? 1 : 0);
  out_ << line << r.event << '\n';
}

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
