#include "host_sim/render/polygon_fill.hpp"

#include <algorithm>
#include <cstddef>
#include <cstring>

namespace cfn::render::detail {
namespace {

using i64 = std::int64_t;

// OpenCV's drawing precision: 16 fractional bits.
constexpr int kShift = 16;
constexpr i64 kOne = i64{1} << kShift;
constexpr i64 kHalf = kOne >> 1;

// Left shifts by multiplication: the values may be negative (a vertex left of or above the
// image), where a shift of a signed value is not defined before C++20. Right shifts of negative
// values are arithmetic with GCC and Clang, as OpenCV's own code assumes.
constexpr i64 scaled(i64 v, int bits) { return v * (i64{1} << bits); }

// Writes pixels of a CV_8UC1 or CV_8UC3 image (the channel count fixed, so a pixel is one store).
template <int kChannels>
struct Pen {
  static constexpr int channels = kChannels;
  std::uint8_t* data;
  std::size_t step;
  int width, height;
  std::uint8_t* covered;  // the coverage image's pixels, or nullptr
  std::size_t covered_step;
  std::uint8_t block[16 * kChannels];  // sixteen pixels of the colour

  Pen(cv::Mat& img, const std::uint8_t* colour, cv::Mat* coverage)
      : data(img.data), step(img.step[0]), width(img.cols), height(img.rows),
        covered(coverage ? coverage->data : nullptr), covered_step(coverage ? coverage->step[0] : 0) {
    for (int i = 0; i < 16; ++i) std::memcpy(block + channels * i, colour, channels);
  }

  void put(int x, int y) const {
    if (static_cast<unsigned>(x) >= static_cast<unsigned>(width) || static_cast<unsigned>(y) >= static_cast<unsigned>(height))
      return;
    std::memcpy(data + static_cast<std::size_t>(y) * step + static_cast<std::size_t>(x) * channels, block, channels);
    if (covered) covered[static_cast<std::size_t>(y) * covered_step + static_cast<std::size_t>(x)] = 255;
  }

  // Pixels x0..x1 (inclusive, both inside the row) of row y.
  void span(int y, int x0, int x1) const {
    if (x1 < x0) return;
    if (covered) std::memset(covered + static_cast<std::size_t>(y) * covered_step + x0, 255, static_cast<std::size_t>(x1 - x0 + 1));
    std::uint8_t* p = data + static_cast<std::size_t>(y) * step + static_cast<std::size_t>(x0) * channels;
    std::size_t bytes = static_cast<std::size_t>(x1 - x0 + 1) * channels;
    if constexpr (channels == 1) {
      std::memset(p, block[0], bytes);
    } else {
      for (; bytes >= sizeof block; bytes -= sizeof block, p += sizeof block) std::memcpy(p, block, sizeof block);
      std::memcpy(p, block, bytes);
    }
  }
};

// cv::clipLine for a size in fixed point: the segment clipped to [0, right] x [0, bottom], the
// same integer steps in the same order. False when nothing of it is inside.
bool clip_segment(i64 right, i64 bottom, i64& x1, i64& y1, i64& x2, i64& y2) {
  const auto code = [&](i64 x, i64 y) { return (x < 0) + (x > right) * 2 + (y < 0) * 4 + (y > bottom) * 8; };
  int c1 = code(x1, y1), c2 = code(x2, y2);
  if ((c1 & c2) == 0 && (c1 | c2) != 0) {
    if (c1 & 12) {
      const i64 a = c1 < 8 ? 0 : bottom;
      x1 += (a - y1) * (x2 - x1) / (y2 - y1);
      y1 = a;
      c1 = (x1 < 0) + (x1 > right) * 2;
    }
    if (c2 & 12) {
      const i64 a = c2 < 8 ? 0 : bottom;
      x2 += (a - y2) * (x2 - x1) / (y2 - y1);
      y2 = a;
      c2 = (x2 < 0) + (x2 > right) * 2;
    }
    if ((c1 & c2) == 0 && (c1 | c2) != 0) {
      if (c1) {
        const i64 a = c1 == 1 ? 0 : right;
        y1 += (a - x1) * (y2 - y1) / (x2 - x1);
        x1 = a;
        c1 = 0;
      }
      if (c2) {
        const i64 a = c2 == 1 ? 0 : right;
        y2 += (a - x2) * (y2 - y1) / (x2 - x1);
        x2 = a;
        c2 = 0;
      }
    }
  }
  return (c1 | c2) == 0;
}

// An 8-connected edge between two points with 16 fractional bits, as OpenCV draws a polygon's
// outline: clipped to the image scaled to fixed point, stepped one pixel at a time along its
// major axis from the end with the smaller coordinate there, the far end drawn rounded.
template <class Pen>
void draw_edge(const Pen& pen, i64 x1, i64 y1, i64 x2, i64 y2) {
  if (!clip_segment(scaled(pen.width, kShift) - 1, scaled(pen.height, kShift) - 1, x1, y1, x2, y2)) return;
  const i64 dx = x2 - x1, dy = y2 - y1;
  const i64 ax = dx < 0 ? -dx : dx, ay = dy < 0 ? -dy : dy;
  const bool along_x = ax > ay;
  // Walk from the end with the smaller major coordinate.
  if ((along_x && dx < 0) || (!along_x && dy < 0)) {
    std::swap(x1, x2);
    std::swap(y1, y2);
  }
  i64 step = 0;
  int count = 0;
  if (along_x) {
    step = scaled(y2 - y1, kShift) / (ax | 1);
    count = static_cast<int>((x2 - x1) >> kShift);
  } else {
    step = scaled(x2 - x1, kShift) / (ay | 1);
    count = static_cast<int>((y2 - y1) >> kShift);
  }
  x1 += kHalf;
  y1 += kHalf;
  pen.put(static_cast<int>((x2 + kHalf) >> kShift), static_cast<int>((y2 + kHalf) >> kShift));
  if (along_x) {
    i64 x = x1 >> kShift;
    for (; count >= 0; --count, ++x, y1 += step) pen.put(static_cast<int>(x), static_cast<int>(y1 >> kShift));
  } else {
    i64 y = y1 >> kShift;
    for (; count >= 0; --count, ++y, x1 += step) pen.put(static_cast<int>(x1 >> kShift), static_cast<int>(y));
  }
}

template <int kChannels>
void fill(cv::Mat& img, const cv::Point* pts, int n, const std::uint8_t* colour, int shift, cv::Mat* coverage) {
  const Pen<kChannels> pen(img, colour, coverage);
  const int up = kShift - shift;  // vertex bits -> 16 fractional bits
  const i64 delta = (i64{1} << shift) >> 1;

  // The outline, edge (n-1, 0) first, and the vertices' bounds; the topmost vertex (the first
  // of them) starts both of the fill's edges.
  i64 xmin = pts[0].x, xmax = pts[0].x, ymin = pts[0].y, ymax = pts[0].y;
  int top = 0;
  i64 px = scaled(pts[n - 1].x, up), py = scaled(pts[n - 1].y, up);
  for (int i = 0; i < n; ++i) {
    const i64 x = pts[i].x, y = pts[i].y;
    if (y < ymin) {
      ymin = y;
      top = i;
    }
    ymax = std::max(ymax, y);
    xmax = std::max(xmax, x);
    xmin = std::min(xmin, x);
    const i64 qx = scaled(x, up), qy = scaled(y, up);
    draw_edge(pen, px, py, qx, qy);
    px = qx;
    py = qy;
  }
  xmin = (xmin + delta) >> shift;
  xmax = (xmax + delta) >> shift;
  ymin = (ymin + delta) >> shift;
  ymax = (ymax + delta) >> shift;
  if (n < 3 || static_cast<int>(xmax) < 0 || static_cast<int>(ymax) < 0 || static_cast<int>(xmin) >= img.cols ||
      static_cast<int>(ymin) >= img.rows)
    return;
  ymax = std::min<i64>(ymax, img.rows - 1);

  // The two edges that bound the row being filled: one walks the vertices forwards from the
  // top, the other backwards. `remaining` counts the edges both may still take, together.
  struct Edge {
    int idx, di;
    i64 x, dx;
    int y_end;
  };
  int y = static_cast<int>(ymin);
  Edge edge[2] = {{top, 1, -kOne, 0, y}, {top, n - 1, -kOne, 0, y}};
  int remaining = n;
  do {
    for (Edge& e : edge) {
      if (y < e.y_end) continue;
      int from = e.idx, to = e.idx + e.di;
      if (to >= n) to -= n;
      for (; remaining-- > 0;) {
        const int ty = static_cast<int>((pts[to].y + delta) >> shift);
        if (ty > y) {
          const i64 xs = scaled(pts[from].x, up), xe = scaled(pts[to].x, up);
          e.y_end = ty;
          e.dx = ((xe - xs) * 2 + (ty - y)) / (2 * static_cast<i64>(ty - y));
          e.x = xs;
          e.idx = to;
          break;
        }
        from = to;
        to += e.di;
        if (to >= n) to -= n;
      }
    }
    if (remaining < 0) break;
    if (y >= 0) {
      const Edge& left = edge[0].x > edge[1].x ? edge[1] : edge[0];
      const Edge& right = edge[0].x > edge[1].x ? edge[0] : edge[1];
      int x1 = static_cast<int>((left.x + kHalf) >> kShift);
      int x2 = static_cast<int>((right.x + kHalf) >> kShift);
      if (x2 >= 0 && x1 < img.cols) pen.span(y, std::max(x1, 0), std::min(x2, img.cols - 1));
    }
    edge[0].x += edge[0].dx;
    edge[1].x += edge[1].dx;
  } while (++y <= static_cast<int>(ymax));
}

}  // namespace

void fill_convex_poly(cv::Mat& img, const cv::Point* pts, int n, const std::uint8_t* colour, int shift,
                      cv::Mat* coverage) {
  CV_Assert(img.depth() == CV_8U && (img.channels() == 1 || img.channels() == 3));
  CV_Assert(pts != nullptr && n > 0 && 1 <= shift && shift <= kShift);
  CV_Assert(coverage == nullptr || (coverage->type() == CV_8U && coverage->size() == img.size()));
  if (img.channels() == 3)
    fill<3>(img, pts, n, colour, shift, coverage);
  else
    fill<1>(img, pts, n, colour, shift, coverage);
}

}  // namespace cfn::render::detail
