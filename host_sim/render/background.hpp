// Internal to cfn_render: the first pass of Camera::render_color, per pixel of the internal
// (supersampled) image: the sky (gradient, clouds, sun) above the horizon, and below it either
// the field (masked, with its fog weight, for the ground texture drawn afterwards) or the ground
// outside the stadium.
//
// Two builds of one computation: the scalar loop, and four pixels at a time with AVX2 (taken
// when the CPU has it). Both do the same IEEE operations in the same order on each pixel (no
// fused multiply-add, the same rounding of the final colour), so they give the same bytes; a
// test renders every condition both ways and compares them (tests/host_sim/render).
#pragma once

#include "host_sim/render/environment.hpp"

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace cfn::render::detail {

// What the pass needs of one frame.
struct BackgroundFrame {
  const Environment* env = nullptr;
  Eigen::Vector3d centre;        // camera centre, world
  Eigen::Vector3d d0, dx, dy;    // ray of pixel (x, y): d0 + x * dx + y * dy, stepped along the row
  double field_x_min = 0, field_x_max = 0, field_y_min = 0, field_y_max = 0;
  const cv::Mat* clouds = nullptr;   // CV_32F 256 x 256 cover, or empty: no cloud layer
  double cloud_scale = 0.25;         // cloud texels per metre
  double cloud_height_m = 400.0;
  const float* fog_lut = nullptr;    // 1025 entries: 1 - exp(-i / 128)
  double cos_sun_disc = 1.0;
};

// The field pixels' bounding box (x0 > x1 when there are none).
struct FieldBox {
  int x0, x1, y0, y1;
};

// Fills `img` (CV_8UC3) except at field pixels, sets `mask` (CV_8U, zeroed by the caller) to
// 255 at field pixels and `fog` (CV_32F) to their fog weight there; other pixels of `fog` are
// left as they were. Returns the field pixels' bounding box.
// `covered` (CV_8U, or nullptr): pixels where it is nonzero are already drawn (the polygons in
// front of the background): neither `img`, `mask` nor `fog` is written there, and their colour
// is not computed. They still count towards the field's box, which does not depend on them.
FieldBox draw_background(const BackgroundFrame& frame, const cv::Mat* covered, cv::Mat& img, cv::Mat& mask, cv::Mat& fog);

// Tests and benchmarks: true forces the scalar loop on a CPU with AVX2. Not thread-safe; set
// it before rendering.
void force_scalar_background(bool on);
bool background_uses_avx2();

}  // namespace cfn::render::detail
