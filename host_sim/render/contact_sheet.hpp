// The contact sheet: one tile per condition of the same scene from the same pose, each the
// colour view next to the network's 64 x 48 gray view scaled up, labelled with the condition.
#pragma once

#include "host_sim/render/camera.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace cfn::render {

struct ContactSheetOptions {
  int tile_width = 320;   // colour view, pixels
  int tile_height = 240;
  int gray_scale = 3;     // the 64 x 48 gray view is shown at this integer scale (nearest)
  int columns = 2;
  std::uint64_t seed = 1;
  double t_s = 0.0;
};

// CV_8UC3 image of all eight conditions, in kAllConditions order.
cv::Mat make_contact_sheet(const Scene& scene, const Pose& pose, const ContactSheetOptions& options = {});

// Writes make_contact_sheet(...) as PNG; throws RenderError naming the path if it cannot.
void write_contact_sheet(const std::string& png_path, const Scene& scene, const Pose& pose,
                         const ContactSheetOptions& options = {});

}  // namespace cfn::render
