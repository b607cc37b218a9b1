// Internal to cfn_render: what each condition looks like (palette, light, fog, weather) and the
// procedural ground texture. Colours are BGR in [0, 255].
#pragma once

#include "host_sim/render/condition.hpp"
#include "host_sim/render/scene.hpp"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>

namespace cfn::render::detail {

// Written per component (the same operations, in the same order, as cv::Vec's a + (b - a) * t,
// so the same bits) because OpenCV's expression operators kept this out of line: the call and
// its return through memory cost a fifth of a frame in the sky loop (perf, 2026-12-18).
[[gnu::always_inline]] inline cv::Vec3d lerp(const cv::Vec3d& a, const cv::Vec3d& b, double t) {
  return {a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t};
}

struct Environment {
  cv::Vec3d sky_zenith, sky_horizon;
  bool clouds = false;             // seeded cloud layer blended into the sky
  cv::Vec3d fog_colour;
  double visibility_m = 1e9;       // fog/haze: colour weight exp(-distance / visibility_m)
  double sky_fog = 0.0;            // how far the sky itself is washed towards fog_colour
  Eigen::Vector3d sun_dir = Eigen::Vector3d::UnitZ();  // unit vector towards the sun (world)
  cv::Vec3d sun_colour{255, 255, 255};
  bool sun_disc = false;           // draw the sun and its glow in the sky
  double ambient = 0.6, diffuse = 0.4;  // Lambert shading of faces
  double shadow = 0.0;             // ground darkening in cast shadows, 0 = no shadows
  cv::Vec3d gate_colour, post_colour, marker_low, marker_high;
  bool lit_gates = false;          // gates and marker tips ignore shading and fog (night)
  cv::Vec3d board_a, board_b, stand_a, stand_b, roof, outside_ground;
  bool stadium_lights = false;
  bool stars = false;
  double rain_streaks_per_kpx = 0.0;  // streaks per 1000 output pixels per frame
};

Environment environment_of(Condition c);

// Ground texture covering the field; texel (0, 0) is the north-west corner (x_min, y_max),
// rows go south. texel_m: metres per texel.
struct GroundTexture {
  cv::Mat bgr;  // CV_8UC3; its allocation has a spare row after it (GroundWarp reads past the last texel)
  double texel_m = 0.1;
};

GroundTexture make_ground_texture(Condition c, const Scene& scene, std::uint64_t seed);

}  // namespace cfn::render::detail
