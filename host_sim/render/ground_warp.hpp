#pragma once
// The field texture seen through the camera, as cv::warpPerspective(INTER_LINEAR,
// BORDER_REPLICATE) of the 8-bit 3-channel texture computes it, a destination row at a time
// in AVX2: the row's source positions four at a time, then its bilinear samples eight at a
// time (a 64-bit gather lane per pair of horizontal taps). docs/performance.md, "The camera".
//
// The bytes are OpenCV 4's (test_ground_warp compares them with cv::warpPerspective):
//  - the inverse homography from cv::invert, as warpPerspective inverts its matrix;
//  - per destination row, blocks of 64 columns (1024 / min(16, rows) when the destination
//    has fewer than 16 rows) with X0 = M0 x0 + M1 y + M2 (likewise Y0, W0) at the block's
//    first column x0, then for column x0 + x1: W = W0 + M6 x1, W = W ? 32 / W : 0,
//    X = round((X0 + M0 x1) * W) clamped to int, in doubles; OpenCV's SSE4.1 loop takes
//    columns in sixteens (its min/max return the product when it is NaN, which converts to
//    INT_MIN), its scalar tail the rest (std::min/std::max return the bound);
//  - X and Y in 1/32 texel; the bilinear weights (32 - ax)(32 - ay), ... sum to 1024 and
//    each channel is (sum + 512) >> 10, what remap's 15-bit table (the same products times
//    32) rounds to; neighbours off the texture are its edge texels.
// The block starts and the sixteens change a position only in its last bit or for a NaN, which
// the tests cannot provoke; they follow OpenCV's imgwarp.cpp as read, not as tested.
#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace cfn::render::detail {

// True when this CPU runs GroundWarp's AVX2 loops, which the camera then uses instead of
// cv::warpPerspective. force_scalar_ground_warp(true) makes it false (tests, benchmarks; not
// thread-safe; set it before rendering).
bool ground_warp_uses_avx2();
void force_scalar_ground_warp(bool on);

// One ground pixel: saturate_cast<uchar>(c (1 - fog) + fog_colour fog) per channel, where
// c = src times (1 - shadow_gain shadow) when `shadowed`. The camera's scalar loop and the
// tail of blend_ground_row both take it.
inline cv::Vec3b blend_ground_pixel(const cv::Vec3b& src, bool shadowed, std::uint8_t shadow, float shadow_gain,
                                    float fog, const cv::Vec3f& fog_colour) {
  cv::Vec3f c(src);
  if (shadowed) c *= 1.0f - shadow_gain * shadow;
  return c * (1.0f - fog) + fog_colour * fog;
}

// The camera's ground, eight pixels at a time: for each pixel x of n whose mask is set,
// dst[x] = saturate_cast<uchar>(c (1 - fog[x]) + fog_colour fog[x]) per channel, where
// c = src[x] times (1 - shadow_gain shadow[x]) when `shadow` is given: render_color's scalar
// loop, the same float operations in its order (no fused multiply-add), rounded half to even.
// Pixels whose mask is 0 keep their bytes. src has GroundWarp::kRowSlack bytes of room after
// its n pixels. Needs ground_warp_uses_avx2().
void blend_ground_row(const std::uint8_t* src, std::uint8_t* dst, const std::uint8_t* mask, const float* fog,
                      const std::uint8_t* shadow, float shadow_gain, const cv::Vec3f& fog_colour, int n);

class GroundWarp {
 public:
  // `to_image` maps texture pixels to pixels of a `width` x `height` destination (the matrix
  // warpPerspective takes without WARP_INVERSE_MAP). `texture` is CV_8UC3, outlives this and
  // has at least five bytes of its allocation after its last texel (cv::Exception otherwise).
  GroundWarp(const cv::Mat& texture, const cv::Matx33d& to_image, int width, int height);

  // Row y of the warped texture: `width` BGR pixels into `bgr`, which has room for
  // kRowSlack bytes more (the vector stores' overhang). Needs ground_warp_uses_avx2().
  // With a `mask` (width bytes), only the pixels the ground will draw are sampled: a pixel
  // whose mask is 0 is left as it was when the other seven of its group of eight (columns
  // 8k .. 8k+7, as blend_ground_row takes them) are 0 too, and in the row's last columns.
  static constexpr int kRowSlack = 32;
  void row(int y, std::uint8_t* bgr, const std::uint8_t* mask = nullptr) const;

 private:
  // Row y's source positions, 1/32 texel fixed point: column x samples at (X[x], Y[x]).
  void row_positions(int y, std::int32_t* X, std::int32_t* Y) const;
  // The texture's bilinear sample at (X, Y), in 1/32 texel (the row's last columns).
  inline cv::Vec3b sample(std::int32_t X, std::int32_t Y) const;

  const cv::Mat& tex_;
  double m_[9];
  int width_ = 0;
  int block_w_ = 1;
};

inline cv::Vec3b GroundWarp::sample(std::int32_t X, std::int32_t Y) const {
  // remap keeps the whole texels as shorts.
  const auto to_short = [](std::int32_t v) { return v < -32768 ? -32768 : (v > 32767 ? 32767 : v); };
  const int sx = to_short(X >> 5), sy = to_short(Y >> 5);
  const int ax = X & 31, ay = Y & 31;
  const int cols = tex_.cols, rows = tex_.rows;
  const std::uint8_t *p00, *p01, *p10, *p11;
  if (static_cast<unsigned>(sx) < static_cast<unsigned>(cols - 1) && static_cast<unsigned>(sy) < static_cast<unsigned>(rows - 1)) {
    p00 = tex_.ptr<std::uint8_t>(sy) + 3 * sx;
    p01 = p00 + 3;
    p10 = p00 + tex_.step[0];
    p11 = p10 + 3;
  } else {
    const auto clamp = [](int v, int hi) { return v < 0 ? 0 : (v > hi ? hi : v); };
    const int xa = clamp(sx, cols - 1), xb = clamp(sx + 1, cols - 1);
    const std::uint8_t* ra = tex_.ptr<std::uint8_t>(clamp(sy, rows - 1));
    const std::uint8_t* rb = tex_.ptr<std::uint8_t>(clamp(sy + 1, rows - 1));
    p00 = ra + 3 * xa;
    p01 = ra + 3 * xb;
    p10 = rb + 3 * xa;
    p11 = rb + 3 * xb;
  }
  const int w00 = (32 - ax) * (32 - ay), w01 = ax * (32 - ay), w10 = (32 - ax) * ay, w11 = ax * ay;
  cv::Vec3b out;
  for (int c = 0; c < 3; ++c) {
    out[c] = static_cast<std::uint8_t>((p00[c] * w00 + p01[c] * w01 + p10[c] * w10 + p11[c] * w11 + 512) >> 10);
  }
  return out;
}

}  // namespace cfn::render::detail
