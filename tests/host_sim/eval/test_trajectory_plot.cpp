// The trajectory plot: speed colours on a given scale (one scale for every plot of a table),
// drawn as binned polylines.
#include <gtest/gtest.h>

#include "host_sim/eval/trajectory_plot.hpp"
#include "tests/support/scratch.hpp"

#include <opencv2/imgcodecs.hpp>

#include <filesystem>

namespace {

using namespace cfn::eval;
namespace fs = std::filesystem;

PlotTrack square_track() {
  PlotTrack t;
  t.centerline = {{-10, -10, 2}, {50, -10, 2}, {50, 10, 2}, {-10, 10, 2}};
  t.corridor_half_width_m = 3.0;
  return t;
}

// A straight flight along y = 0 from x = 0 to 40 m at `speed`; returns the pixel drawn at x = 20.
cv::Vec3b pixel_at_middle(double speed, double scale) {
  std::vector<PlotSample> samples;
  for (int i = 0; i <= 400; ++i) samples.push_back({Eigen::Vector3d(0.1 * i, 0.0, 2.0), speed, true});
  const fs::path file = cfn::test_support::scratch_path("plot_test.png");
  write_trajectory_png(file, square_track(), samples, {}, "test", scale);
  const cv::Mat img = cv::imread(file.string());
  fs::remove(file);
  // The view starts at x_min = -10 - (3 + 1) m, y_max = 14 m; 8 px per metre, 40 px margin.
  return img.at<cv::Vec3b>(40 + (14 - 0) * 8, 40 + (20 + 14) * 8);
}

TEST(TrajectoryPlot, SpeedColourFollowsTheGivenScale) {
  const auto expect_colour = [](const cv::Vec3b& got, const std::array<uint8_t, 3>& want) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(int{got[c]}, int{want[static_cast<size_t>(c)]}, 2) << "channel " << c;
  };
  expect_colour(pixel_at_middle(10.0, 20.0), speed_colour_bgr(10.0, 20.0));  // mid scale: green
  expect_colour(pixel_at_middle(10.0, 10.0), speed_colour_bgr(10.0, 10.0));  // top of the scale: dark red
  EXPECT_NE(speed_colour_bgr(10.0, 20.0), speed_colour_bgr(10.0, 10.0));
}

TEST(TrajectoryPlot, BinsCoverTheScaleAndClampAboveIt) {
  EXPECT_EQ(speed_bin(0.0, 20.0), 0);
  EXPECT_EQ(speed_bin(20.0, 20.0), kSpeedBins - 1);
  EXPECT_EQ(speed_bin(35.0, 20.0), kSpeedBins - 1);
  EXPECT_EQ(speed_bin(10.0, 20.0), kSpeedBins / 2);
}

}  // namespace
