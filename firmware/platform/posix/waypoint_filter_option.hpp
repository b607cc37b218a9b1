// --waypoint-filter GAIN, shared by the programs that fly on perception waypoints (fc_sil,
// cfn race, cfn eval, cfn dataset, cfn learn): the firmware node's WaypointFilter
// (firmware/core/pilot/waypoint_filter.hpp) with this gain; 0 = off (each frame's waypoints
// held as the CNN gave them, the firmware's default).
#pragma once

#include "firmware/core/pilot/waypoint_filter.hpp"

#include <CLI/CLI.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

namespace cfn::sil {

// The firmware's own setting (pilot::WaypointFilterConfig{}), as a gain: the options' default.
inline double default_waypoint_filter_gain() {
  const pilot::WaypointFilterConfig c{};
  return c.enabled ? static_cast<double>(c.gain.raw()) / 65536.0 : 0.0;
}

inline void add_waypoint_filter_option(CLI::App& app, double& gain) {
  app.add_option("--waypoint-filter", gain,
                 "on perception waypoints: the firmware's waypoint filter with this gain in (0, 1] (weight of "
                 "each new frame; between frames the waypoints follow the vehicle's motion); 0 = off")
      ->capture_default_str();
}

// The gain in thousandths; refuses a gain outside [0, 1], and a filter other than the default
// without --perception (where it would change nothing).
inline int waypoint_filter_milli(double gain, bool perception) {
  if (!(gain >= 0.0 && gain <= 1.0))
    throw std::runtime_error("--waypoint-filter " + std::to_string(gain) + ": the gain must be in [0, 1] (0 = off)");
  const int milli = static_cast<int>(std::lround(gain * 1000.0));
  if (gain > 0.0 && milli == 0) throw std::runtime_error("--waypoint-filter: a gain below 0.001 is not representable");
  if (!perception && gain != default_waypoint_filter_gain())
    throw std::runtime_error("--waypoint-filter needs --perception");
  return milli;
}

inline pilot::WaypointFilterConfig waypoint_filter_config(int milli) {
  pilot::WaypointFilterConfig c;
  c.enabled = milli != 0;
  if (c.enabled) c.gain = fx::Q16::from_milli(milli);
  return c;
}

// The filter a program's --waypoint-filter asks for (checked as above).
inline pilot::WaypointFilterConfig waypoint_filter_of(double gain, bool perception) {
  return waypoint_filter_config(waypoint_filter_milli(gain, perception));
}

}  // namespace cfn::sil
