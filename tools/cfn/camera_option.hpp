// The camera's up-tilt and supersampling as `cfn` options, the same for every subcommand that
// renders the camera or reads its geometry (dataset, eval, race, perception-error), so that an
// experiment records, measures and flies one camera.
#pragma once

#include "host_sim/render/camera.hpp"

#include <CLI/CLI.hpp>

namespace cfn::cli {

// The range render::CameraParams accepts, checked when the option is parsed.
inline CLI::Range camera_uptilt_range() { return CLI::Range(render::kMinUptiltDeg, render::kMaxUptiltDeg); }

inline void add_camera_uptilt_option(CLI::App& app, double& uptilt_deg) {
  app.add_option("--camera-uptilt", uptilt_deg,
                 "the camera's up-tilt above the body's x axis, deg (default 25, the shipped network's; "
                 "another tilt is an experiment: docs/training.md, \"A camera tilted further up\")")
      ->check(camera_uptilt_range());
}

inline void add_camera_supersample_option(CLI::App& app, int& supersample) {
  app.add_option("--camera-supersample", supersample,
                 "the camera's internal pixels per output pixel along each axis (default 3, the shipped "
                 "network's; 2 draws a frame in about half the time, edges less anti-aliased: an experiment, "
                 "docs/performance.md)")
      ->check(CLI::Range(render::kMinSupersample, render::kMaxSupersample));
}

}  // namespace cfn::cli
