// What the camera and the plots see of a track, derived from the track once per race.
#pragma once

#include "host_sim/eval/trajectory_plot.hpp"
#include "host_sim/render/camera.hpp"
#include "host_sim/world/centerline.hpp"
#include "host_sim/world/gate.hpp"
#include "host_sim/world/track.hpp"

#include <vector>

namespace cfn::eval {

// Corridor boundary markers are placed every kMarkerSpacing_m along the centerline, on the
// ground, at ± corridor_half_width_m.
constexpr double kMarkerSpacing_m = 4.0;

render::Scene scene_of(const world::Track& track, const world::Centerline& centerline,
                       const std::vector<world::Gate>& gates);

PlotTrack plot_track_of(const world::Track& track, const world::Centerline& centerline,
                        const std::vector<world::Gate>& gates);

}  // namespace cfn::eval
