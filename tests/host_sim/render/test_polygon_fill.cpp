// fill_convex_poly gives cv::fillConvexPoly's bytes (LINE_8): random convex polygons inside,
// across and far outside the image, in both image types and several vertex precisions, and
// polygons of any shape (the algorithm is followed step for step, not only for convex input).
#include "host_sim/render/polygon_fill.hpp"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace {

using cfn::render::detail::fill_convex_poly;

// Pixels (in bytes) where the two fills differ, on a random background.
int differing(const std::vector<cv::Point>& pts, int type, int shift, const cv::Scalar& colour, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat expected(144, 192, type);
  rng.fill(expected, cv::RNG::UNIFORM, 0, 256);
  cv::Mat got = expected.clone();
  cv::fillConvexPoly(expected, pts.data(), static_cast<int>(pts.size()), colour, cv::LINE_8, shift);
  std::uint8_t bytes[3];
  for (int c = 0; c < 3; ++c) bytes[c] = cv::saturate_cast<std::uint8_t>(colour[c]);
  fill_convex_poly(got, pts.data(), static_cast<int>(pts.size()), bytes, shift);
  cv::Mat diff;
  cv::absdiff(expected, got, diff);
  return cv::countNonZero(diff.reshape(1));
}

// A convex polygon: n points on an ellipse (a random centre, radii and rotation), in order.
std::vector<cv::Point> convex(cv::RNG& rng, int n, double reach, int shift) {
  const double cx = rng.uniform(-reach, 192 + reach), cy = rng.uniform(-reach, 144 + reach);
  const double rx = std::exp(rng.uniform(std::log(0.2), std::log(3 * reach + 1)));
  const double ry = std::exp(rng.uniform(std::log(0.2), std::log(3 * reach + 1)));
  const double turn = rng.uniform(0.0, 2 * CV_PI), start = rng.uniform(0.0, 2 * CV_PI);
  std::vector<double> angles(static_cast<std::size_t>(n));
  for (double& a : angles) a = rng.uniform(0.0, 2 * CV_PI);
  std::sort(angles.begin(), angles.end());
  std::vector<cv::Point> pts;
  const double scale = 1 << shift;
  for (double a : angles) {
    const double ex = rx * std::cos(a + start), ey = ry * std::sin(a + start);
    const double x = cx + ex * std::cos(turn) - ey * std::sin(turn), y = cy + ex * std::sin(turn) + ey * std::cos(turn);
    pts.emplace_back(static_cast<int>(std::lround(x * scale)), static_cast<int>(std::lround(y * scale)));
  }
  return pts;
}

TEST(RenderPolygonFill, GivesFillConvexPolysBytesForConvexPolygons) {
  cv::RNG rng(11);
  int polygons = 0;
  for (int type : {CV_8UC3, CV_8UC1}) {
    for (int shift : {1, 4, 8, 16}) {
      for (double reach : {0.0, 40.0, 600.0}) {  // inside the image, across its edges, far outside
        for (int k = 0; k < 400; ++k) {
          const int n = rng.uniform(1, 13);
          const auto pts = convex(rng, n, reach, shift);
          const cv::Scalar colour(rng.uniform(0.0, 255.0), rng.uniform(0.0, 255.0), rng.uniform(0.0, 255.0));
          ASSERT_EQ(differing(pts, type, shift, colour, static_cast<std::uint64_t>(k)), 0)
              << "type " << type << ", shift " << shift << ", reach " << reach << ", polygon " << k;
          ++polygons;
        }
      }
    }
  }
  EXPECT_EQ(polygons, 2 * 4 * 3 * 400);
}

// Any vertices, convex or not, with repeats and collinear runs: the same steps give the same bytes.
TEST(RenderPolygonFill, GivesFillConvexPolysBytesForAnyVertices) {
  cv::RNG rng(12);
  for (int k = 0; k < 3000; ++k) {
    const int n = rng.uniform(1, 9), shift = k % 5 == 0 ? 2 : 4;
    std::vector<cv::Point> pts;
    for (int i = 0; i < n; ++i) {
      if (i > 0 && rng.uniform(0, 4) == 0) {
        pts.push_back(pts.back());  // a repeated vertex
        continue;
      }
      pts.emplace_back(rng.uniform(-300, 500) * (1 << shift) + rng.uniform(0, 1 << shift),
                       rng.uniform(-300, 450) * (1 << shift) + rng.uniform(0, 1 << shift));
    }
    ASSERT_EQ(differing(pts, k % 2 ? CV_8UC1 : CV_8UC3, shift, cv::Scalar(17, 200, 96), static_cast<std::uint64_t>(k)), 0)
        << "polygon " << k;
  }
}

// The colour's bytes are cv::fillConvexPoly's rounding of its Scalar (half to even), and a
// polygon covering the whole image fills every pixel.
TEST(RenderPolygonFill, FillsTheWholeImageWithTheRoundedColour) {
  const std::vector<cv::Point> all = {{-800, -800}, {400 * 16, -800}, {400 * 16, 300 * 16}, {-800, 300 * 16}};
  EXPECT_EQ(differing(all, CV_8UC3, 4, cv::Scalar(10.5, 11.5, 254.5), 1), 0);
  cv::Mat img(144, 192, CV_8UC3, cv::Scalar::all(0));
  const std::uint8_t bytes[3] = {10, 12, 254};
  fill_convex_poly(img, all.data(), 4, bytes, 4);
  EXPECT_EQ(cv::countNonZero(img.reshape(1) != 0), 144 * 192 * 3);
  EXPECT_EQ(img.at<cv::Vec3b>(143, 191), cv::Vec3b(10, 12, 254));
}

}  // namespace

namespace {

// The coverage image marks exactly the pixels the fill wrote: drawn with a colour no pixel had
// before, the changed pixels.
TEST(RenderPolygonFill, MarksTheCoverageOfEveryPixelItWrites) {
  cv::RNG rng(14);
  for (int k = 0; k < 2000; ++k) {
    const auto pts = convex(rng, rng.uniform(1, 13), k % 2 ? 40.0 : 600.0, 4);
    for (int type : {CV_8UC3, CV_8UC1}) {
      cv::Mat img(144, 192, type, cv::Scalar::all(0)), coverage(144, 192, CV_8U, cv::Scalar(0));
      const std::uint8_t colour[3] = {9, 1, 200};
      fill_convex_poly(img, pts.data(), static_cast<int>(pts.size()), colour, 4, &coverage);
      cv::Mat written = img.reshape(1, img.rows * img.cols) != 0;  // one row per pixel
      cv::reduce(written, written, 1, cv::REDUCE_MAX);
      cv::Mat diff = written.reshape(1, img.rows) != coverage;
      ASSERT_EQ(cv::countNonZero(diff), 0) << "polygon " << k << ", type " << type;
    }
  }
}

// round_half_away is std::lround: at exact halves, either side of them, and on random values.
TEST(RenderPolygonFill, RoundsVerticesAsLroundDoes) {
  using cfn::render::detail::round_half_away;
  std::vector<double> values = {0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 0.49999999999999994, -0.49999999999999994,
                                4503599627370495.5, -4503599627370495.5};
  for (int k = -5000; k <= 5000; ++k) {
    const double half = k + 0.5;
    values.insert(values.end(), {half, std::nextafter(half, 1e9), std::nextafter(half, -1e9), k / 16.0});
  }
  cv::RNG rng(13);
  for (int i = 0; i < 100000; ++i) values.push_back(rng.uniform(-1e7, 1e7));
  for (double v : values) ASSERT_EQ(round_half_away(v), std::lround(v)) << v;
}

}  // namespace
