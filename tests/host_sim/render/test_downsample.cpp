// downsample_area gives cv::resize(INTER_AREA)'s bytes for whole factors: random images, and
// images whose blocks sum to exact halves (where the rounding decides).
#include "host_sim/render/downsample.hpp"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

namespace {

using cfn::render::detail::downsample_area;

int differing(const cv::Mat& src, int factor) {
  cv::Mat expected, got, diff;
  cv::resize(src, expected, cv::Size(src.cols / factor, src.rows / factor), 0, 0, cv::INTER_AREA);
  downsample_area(src, factor, got);
  if (got.size() != expected.size() || got.type() != expected.type()) return -1;
  cv::absdiff(expected, got, diff);
  return cv::countNonZero(diff.reshape(1));
}

TEST(RenderDownsample, GivesResizeAreasBytesForWholeFactors) {
  cv::RNG rng(5);
  for (int factor = 2; factor <= 8; ++factor) {
    for (const cv::Size out : {cv::Size(64, 48), cv::Size(1, 1), cv::Size(7, 3), cv::Size(160, 120)}) {
      cv::Mat src(out.height * factor, out.width * factor, CV_8UC3);
      rng.fill(src, cv::RNG::UNIFORM, 0, 256);
      EXPECT_EQ(differing(src, factor), 0) << "factor " << factor << ", " << out;
    }
  }
}

// Factor 4: a block summing to 16 k + 8 is k + 0.5 exactly, which rounds to the even neighbour.
TEST(RenderDownsample, RoundsExactHalvesAsResizeDoes) {
  cv::Mat src(48 * 4, 64 * 4, CV_8UC3, cv::Scalar::all(0));
  for (int y = 0; y < src.rows; y += 4) {
    for (int x = 0; x < src.cols; x += 4) {
      const int k = (x / 4 + 3 * (y / 4)) % 15;  // block value k + 0.5
      for (int c = 0; c < 3; ++c) {
        src.at<cv::Vec3b>(y, x)[c] = static_cast<uchar>(16 * k + 8);
      }
    }
  }
  EXPECT_EQ(differing(src, 4), 0);
}

TEST(RenderDownsample, RejectsASizeThatIsNotAMultipleOfTheFactor) {
  cv::Mat src(10, 10, CV_8UC3, cv::Scalar::all(9)), dst;
  EXPECT_THROW(downsample_area(src, 3, dst), cv::Exception);
}

}  // namespace
