#pragma once
// The camera's supersampled frame brought down to its output size: cv::resize(INTER_AREA) by
// a whole factor, with OpenCV's bytes.
#include <opencv2/core.hpp>

namespace cfn::render::detail {

// dst = src (CV_8UC3, each side a multiple of `factor`, 2..8) shrunk by `factor`, each pixel
// the mean of its factor x factor block as cv::resize(..., INTER_AREA) computes it. For a
// factor of 3 or more that is OpenCV's scalar loop, written here without its per-sample offset
// table and thread dispatch: the block's integer sum times the float 1/factor^2, rounded half
// to even. A factor of 2 takes OpenCV's vector path, which rounds (sum + 2) / 4 down, so it is
// left to cv::resize. (test_render_downsample compares the two.)
void downsample_area(const cv::Mat& src, int factor, cv::Mat& dst);

}  // namespace cfn::render::detail
