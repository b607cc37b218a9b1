// Pilot gain files: a racing pilot's gains (firmware/core/pilot/racing_pilot.hpp) changed from
// the host without rebuilding the firmware, to retune a teacher of `cfn learn` or fly a retuned
// pilot in `cfn eval`. One "name value" pair per line, the names being RacingPilotGains' fields;
// `#` starts a comment; fields not named keep the base pilot's value:
//
//   # PID2 at 10 m/s (docs/results.md, "Retuning the teachers")
//   cruise_speed_m_s 10
//   cruise_elevator 0.53
//
// Values are in the field's units (target_waypoint and heading_waypoint are 0-based waypoint
// indices; a file naming target_waypoint alone moves the heading waypoint with it) and become the
// firmware's Q16.16 by rounding to the nearest 1/65536, as the pilot table holds them.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

#include "firmware/core/pilot/racing_pilot.hpp"

namespace cfn::eval {

class PilotGainsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `base` with the fields the text sets. Throws PilotGainsError naming `where` (a file name), the
// line and the field: an unknown name, a missing or malformed value, a value out of its range,
// or a field set twice.
pilot::RacingPilotGains parse_pilot_gains(const std::string& text, const pilot::RacingPilotGains& base,
                                          const std::string& where);
pilot::RacingPilotGains read_pilot_gains(const std::filesystem::path& file, const pilot::RacingPilotGains& base);

// The file's fields, one "name value" line each (every field, in declaration order), each value
// exactly the Q16.16 the firmware holds, so reading it back gives the same gains.
std::string format_pilot_gains(const pilot::RacingPilotGains& gains);

}  // namespace cfn::eval
