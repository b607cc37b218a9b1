#pragma once
// The camera's polygons filled with cv::fillConvexPoly's bytes, without its per-call overhead.
//
// Why: the stadium, the gates, the markers and their shadows are a few hundred convex polygons
// a frame, and cv::fillConvexPoly was a sixth of a frame (perf, 2026-12-25): a trace region, a
// Mat header and a vector of its points per call, and a three-channel row fill a byte at a time.
// The camera's pixels are the network's input, so the fill must not change one of them.
//
// What: OpenCV 4.6's fill of a convex polygon with LINE_8 edges, as integer arithmetic on the
// same fixed-point values (16 fractional bits): each edge drawn as an 8-connected line clipped to
// the image (cv::clipLine's arithmetic), then the polygon's rows filled between its left and right
// edges, rounded to the nearest pixel. Written from the algorithm; test_render_polygon_fill
// compares it with cv::fillConvexPoly on random polygons, inside, across and far outside the image.
#include <cstdint>

#include <opencv2/core.hpp>

namespace cfn::render::detail {

// cv::fillConvexPoly(img, pts, n, colour, cv::LINE_8, shift) for a CV_8UC1 or CV_8UC3 image:
// `pts` are n >= 1 vertices with `shift` (1..16) fractional bits, `colour` holds img.channels()
// bytes (what cv::fillConvexPoly makes of its Scalar: each channel saturate_cast<uchar>).
// Whole-pixel vertices (shift 0) are not taken: OpenCV draws their edges another way.
// `coverage`, when given, is a CV_8U image of img's size: every pixel the fill writes is set to
// 255 there (the camera draws its polygons first and its background only where none fell).
void fill_convex_poly(cv::Mat& img, const cv::Point* pts, int n, const std::uint8_t* colour, int shift,
                      cv::Mat* coverage = nullptr);

// std::lround(v) for |v| < 2^52, without a call: the integer part, moved one away from zero
// when the fraction dropped (exact: v minus its integer part) is at least a half. The camera's
// fixed-point vertices are rounded with it.
inline long round_half_away(double v) {
  const long whole = static_cast<long>(v);  // toward zero
  const double fraction = v - static_cast<double>(whole);
  return whole + (fraction >= 0.5) - (fraction <= -0.5);
}

}  // namespace cfn::render::detail
