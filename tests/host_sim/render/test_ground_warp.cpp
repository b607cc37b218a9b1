// GroundWarp gives cv::warpPerspective's bytes (INTER_LINEAR, BORDER_REPLICATE) on
// homographies like the camera's: the field seen from a few metres up, near and far, across the
// horizon (where the source position runs off to infinity and the divisor through zero), tilted
// and rolled, onto destinations of many sizes (fewer than 16 rows changes OpenCV's blocks;
// widths not a multiple of 8 or 16 take the scalar tails); on random homographies over a small
// texture (most samples off its edges); and on exact half-way positions.
#include "host_sim/render/ground_warp.hpp"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

namespace {

using cfn::render::detail::GroundWarp;

// A random texture with the spare row GroundWarp's gathers need after the last texel.
cv::Mat random_texture(int rows, int cols, cv::RNG& rng) {
  cv::Mat storage(rows + 1, cols, CV_8UC3);
  rng.fill(storage, cv::RNG::UNIFORM, 0, 256);
  return storage.rowRange(0, rows);
}

cv::Mat warp_by_rows(const cv::Mat& tex, const cv::Matx33d& h, cv::Size size) {
  cv::Mat out(size, CV_8UC3);
  const GroundWarp warp(tex, h, size.width, size.height);
  std::vector<std::uint8_t> row(3 * static_cast<std::size_t>(size.width) + GroundWarp::kRowSlack);
  for (int y = 0; y < size.height; ++y) {
    warp.row(y, row.data());
    std::memcpy(out.ptr(y), row.data(), 3 * static_cast<std::size_t>(size.width));
  }
  return out;
}

int differing(const cv::Mat& tex, const cv::Matx33d& h, cv::Size size) {
  cv::Mat expected, diff;
  cv::warpPerspective(tex, expected, cv::Mat(h), size, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::absdiff(expected, warp_by_rows(tex, h, size), diff);
  return cv::countNonZero(diff.reshape(1));
}

// A camera at `height` metres over a plane textured at `texel` metres, looking `pitch` below the
// horizon with `roll` and `yaw`: texture pixel -> image pixel.
cv::Matx33d camera_homography(double height, double pitch, double roll, double yaw, double f, cv::Size size,
                              double texel, cv::Point2d offset) {
  const double cp = std::cos(pitch), sp = std::sin(pitch), cr = std::cos(roll), sr = std::sin(roll);
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  // World (x east, y north, z up) to camera (x right, y down, z forward), looking north.
  const cv::Matx33d look(1, 0, 0, 0, 0, -1, 0, 1, 0);
  const cv::Matx33d yaw_m(cy, sy, 0, -sy, cy, 0, 0, 0, 1);
  const cv::Matx33d pitch_m(1, 0, 0, 0, cp, -sp, 0, sp, cp);
  const cv::Matx33d roll_m(cr, -sr, 0, sr, cr, 0, 0, 0, 1);
  const cv::Matx33d r = roll_m * pitch_m * look * yaw_m;
  const cv::Vec3d centre(offset.x, offset.y, height);
  const cv::Vec3d t = -(r * centre);
  const cv::Matx33d plane(r(0, 0), r(0, 1), t[0], r(1, 0), r(1, 1), t[1], r(2, 0), r(2, 1), t[2]);
  const cv::Matx33d k(f, 0, 0.5 * size.width, 0, f, 0.5 * size.height, 0, 0, 1);
  const cv::Matx33d tex_to_world(texel, 0, -60.0, 0, -texel, 40.0, 0, 0, 1);
  return k * plane * tex_to_world;
}

TEST(GroundWarp, GivesWarpPerspectivesBytesOnCameraViewsOfTheField) {
  if (!cfn::render::detail::ground_warp_uses_avx2()) GTEST_SKIP() << "no AVX2: the camera uses cv::warpPerspective";
  cv::RNG fill(3);
  const cv::Mat tex = random_texture(800, 1200, fill);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const cv::Size sizes[] = {{192, 144}, {192, 70}, {64, 48}, {320, 240}, {200, 15}, {97, 3}, {1, 1}, {130, 17}, {700, 9}};
  long pixels = 0, differing = 0;
  for (int i = 0; i < 300; ++i) {
    const cv::Size size = sizes[i % (sizeof(sizes) / sizeof(sizes[0]))];
    const double height = 0.3 + 20.0 * u(rng);
    const double pitch = (-20.0 + 110.0 * u(rng)) * M_PI / 180.0;  // above the horizon too
    const double roll = (-60.0 + 120.0 * u(rng)) * M_PI / 180.0;
    const double yaw = 2.0 * M_PI * u(rng);
    const double f = (0.4 + 1.2 * u(rng)) * size.width;
    const cv::Point2d at(-70.0 + 140.0 * u(rng), -50.0 + 100.0 * u(rng));
    const cv::Matx33d h = camera_homography(height, pitch, roll, yaw, f, size, 0.1, at);
    differing += ::differing(tex, h, size);
    pixels += size.area();
  }
  EXPECT_EQ(differing, 0) << "of " << pixels << " pixels x 3 channels";
  EXPECT_GT(pixels, 1500000);
}

TEST(GroundWarp, GivesWarpPerspectivesBytesOnRandomHomographies) {
  if (!cfn::render::detail::ground_warp_uses_avx2()) GTEST_SKIP() << "no AVX2: the camera uses cv::warpPerspective";
  cv::RNG fill(4);
  const cv::Mat tex = random_texture(37, 53, fill);  // small: most samples fall off its edges
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  long differing = 0;
  for (int i = 0; i < 400; ++i) {
    cv::Matx33d h;
    for (int k = 0; k < 9; ++k) h.val[k] = n(rng);
    h.val[8] += 2.0;
    if (std::abs(cv::determinant(h)) < 1e-3) continue;
    const cv::Size size(1 + i % 150, 1 + (i * 7) % 40);
    differing += ::differing(tex, h, size);
  }
  EXPECT_EQ(differing, 0);
}

// Scales by powers of two and shifts by odd multiples of 1/64 pixel: every source position is
// exact and lies half-way between two of the warp's 1/32-pixel steps, so the rounding of ties
// (to even, as cvRound) decides every pixel.
TEST(GroundWarp, RoundsHalfwayPositionsAsWarpPerspectiveDoes) {
  if (!cfn::render::detail::ground_warp_uses_avx2()) GTEST_SKIP() << "no AVX2: the camera uses cv::warpPerspective";
  cv::RNG fill(5);
  const cv::Mat tex = random_texture(64, 96, fill);
  long differing = 0;
  for (const double scale : {0.25, 0.5, 1.0, 2.0}) {
    for (int k = -9; k <= 9; k += 2) {
      const cv::Matx33d h(scale, 0, k / 64.0, 0, scale, -k / 64.0 + 3.0, 0, 0, 1);
      differing += ::differing(tex, h, cv::Size(85, 50));
    }
  }
  EXPECT_EQ(differing, 0);
}

TEST(GroundWarp, RejectsATextureWithNoByteAfterItsLastTexel) {
  const cv::Mat tight(8, 8, CV_8UC3, cv::Scalar::all(1));
  EXPECT_THROW(GroundWarp(tight, cv::Matx33d::eye(), 4, 4), cv::Exception);
  cv::RNG fill(1);
  EXPECT_NO_THROW(GroundWarp(random_texture(8, 8, fill), cv::Matx33d::eye(), 4, 4));
}

// blend_ground_row against the camera's scalar loop (camera.cpp, "2. Ground"), on random rows:
// masks with runs and single pixels, fog weights over [0, 1], shadows or none, lengths that
// leave tails. Pixels outside the mask keep their bytes.
TEST(GroundWarp, BlendGroundRowGivesTheScalarLoopsBytes) {
  if (!cfn::render::detail::ground_warp_uses_avx2()) GTEST_SKIP() << "no AVX2: the camera uses its scalar loop";
  std::mt19937 rng(13);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  long differing = 0, blended = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const int n = 1 + trial % 203;
    const bool with_shadow = trial % 3 != 0;
    const float gain = unit(rng) * 0.6f;
    const cv::Vec3f fog_colour(255.0f * unit(rng), 255.0f * unit(rng), 255.0f * unit(rng));
    std::vector<std::uint8_t> src(3 * n + GroundWarp::kRowSlack), mask(n), shadow(n), before(3 * n);
    std::vector<float> fog(n);
    for (auto& v : src) v = static_cast<std::uint8_t>(byte(rng));
    for (auto& v : before) v = static_cast<std::uint8_t>(byte(rng));
    std::uint8_t run = 0;
    for (int x = 0; x < n; ++x) {
      if (byte(rng) < 40) run = run ? 0 : 255;  // runs of field and not, with flips
      mask[x] = byte(rng) < 12 ? static_cast<std::uint8_t>(255 - run) : run;
      fog[x] = byte(rng) < 20 ? (byte(rng) < 128 ? 0.0f : 1.0f) : unit(rng);
      shadow[x] = static_cast<std::uint8_t>(byte(rng) < 128 ? 0 : byte(rng));
    }
    std::vector<std::uint8_t> expected = before, got = before;
    for (int x = 0; x < n; ++x) {
      if (!mask[x]) continue;
      cv::Vec3f c(cv::Vec3b(src[3 * x], src[3 * x + 1], src[3 * x + 2]));
      if (with_shadow) c *= 1.0f - gain * shadow[x];
      const cv::Vec3b v = c * (1.0f - fog[x]) + fog_colour * fog[x];
      for (int k = 0; k < 3; ++k) expected[3 * x + k] = v[k];
      ++blended;
    }
    cfn::render::detail::blend_ground_row(src.data(), got.data(), mask.data(), fog.data(),
                                          with_shadow ? shadow.data() : nullptr, gain, fog_colour, n);
    for (int i = 0; i < 3 * n; ++i) differing += expected[i] != got[i];
  }
  EXPECT_EQ(differing, 0) << "bytes, of " << blended << " pixels blended";
}

}  // namespace
