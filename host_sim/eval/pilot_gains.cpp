#include "host_sim/eval/pilot_gains.hpp"

#include "host_sim/bridge/sim_messages.hpp"
#include "host_sim/eval/number_text.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

namespace cfn::eval {
namespace {

using fx::Q16;

struct Field {
  const char* name;
  Q16 pilot::RacingPilotGains::*q16;                // null for a waypoint index
  std::size_t pilot::RacingPilotGains::*index;       // the waypoint index, when q16 is null
  double lowest, highest;             // the accepted range, in the field's units
};

// Every field of RacingPilotGains, in declaration order, with a range that keeps the pilot
// law's products inside Q16.16 (gains up to 100, speeds up to 50 m/s).
constexpr double kLastWaypoint = static_cast<double>(pilot::kWaypointCount - 1);
constexpr std::array<Field, 12> kFields{{
    {"target_waypoint", nullptr, &pilot::RacingPilotGains::target_waypoint, 0, kLastWaypoint},
    {"heading_waypoint", nullptr, &pilot::RacingPilotGains::heading_waypoint, 0, kLastWaypoint},
    {"cruise_speed_m_s", &pilot::RacingPilotGains::cruise_speed_m_s, nullptr, 0, 50},
    {"heading_gain", &pilot::RacingPilotGains::heading_gain, nullptr, 0, 100},
    {"lateral_offset_gain", &pilot::RacingPilotGains::lateral_offset_gain, nullptr, 0, 100},
    {"lateral_velocity_gain", &pilot::RacingPilotGains::lateral_velocity_gain, nullptr, 0, 100},
    {"speed_gain", &pilot::RacingPilotGains::speed_gain, nullptr, 0, 100},
    {"cruise_elevator", &pilot::RacingPilotGains::cruise_elevator, nullptr, -1, 1},
    {"height_gain", &pilot::RacingPilotGains::height_gain, nullptr, 0, 100},
    {"vertical_velocity_gain", &pilot::RacingPilotGains::vertical_velocity_gain, nullptr, 0, 100},
    {"hover_throttle", &pilot::RacingPilotGains::hover_throttle, nullptr, 0, 1},
    {"min_cos_tilt", &pilot::RacingPilotGains::min_cos_tilt, nullptr, 0.01, 1},
}};

[[noreturn]] void fail(const std::string& where, int line, const std::string& what) {
  throw PilotGainsError(where + ":" + std::to_string(line) + ": " + what);
}

}  // namespace

pilot::RacingPilotGains parse_pilot_gains(const std::string& text, const pilot::RacingPilotGains& base,
                                          const std::string& where) {
  pilot::RacingPilotGains g = base;
  std::array<bool, kFields.size()> seen{};
  std::istringstream lines(text);
  int n = 0;
  for (std::string line; std::getline(lines, line);) {
    ++n;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    std::string name, value, extra;
    if (!(words >> name)) continue;  // blank or comment
    if (!(words >> value)) fail(where, n, "'" + name + "' has no value");
    if (words >> extra) fail(where, n, "'" + name + "': one value expected, also got '" + extra + "'");
    std::size_t f = 0;
    while (f < kFields.size() && name != kFields[f].name) ++f;
    if (f == kFields.size()) {
      std::string known;
      for (const Field& k : kFields) known += std::string(known.empty() ? "" : ", ") + k.name;
      fail(where, n, "unknown gain '" + name + "' (known: " + known + ")");
    }
    if (seen[f]) fail(where, n, "'" + name + "' is set twice");
    seen[f] = true;
    const Field& field = kFields[f];
    const std::optional<double> parsed = parse_whole_double(value);
    if (!parsed || !std::isfinite(*parsed)) fail(where, n, "'" + name + "': '" + value + "' is not a number");
    const double v = *parsed;
    if (v < field.lowest || v > field.highest) {
      std::ostringstream range;
      range << "'" << name << "' = " << value << " is outside [" << field.lowest << ", " << field.highest << "]";
      fail(where, n, range.str());
    }
    if (field.q16 == nullptr) {
      if (v != std::floor(v)) fail(where, n, "'" + name + "' is a waypoint index (a whole number)");
      g.*field.index = static_cast<std::size_t>(v);
    } else {
      g.*field.q16 = Q16::from_raw(bridge::to_q16(v));
    }
  }
  // A file that moves the target and does not name the heading waypoint keeps the nose on the
  // target, as every file written before the heading waypoint existed meant (pid1-wp*.gains).
  if (seen[0] && !seen[1]) g.heading_waypoint = g.target_waypoint;
  return g;
}

pilot::RacingPilotGains read_pilot_gains(const std::filesystem::path& file, const pilot::RacingPilotGains& base) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw PilotGainsError(file.string() + ": cannot read the pilot gains file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_pilot_gains(text.str(), base, file.string());
}

std::string format_pilot_gains(const pilot::RacingPilotGains& gains) {
  std::string out;
  char line[96];
  for (const Field& f : kFields) {
    if (f.q16 == nullptr)
      std::snprintf(line, sizeof line, "%s %zu\n", f.name, gains.*f.index);
    else
      std::snprintf(line, sizeof line, "%s %.17g\n", f.name, bridge::from_q16((gains.*f.q16).raw()));
    out += line;
  }
  return out;
}

}  // namespace cfn::eval
