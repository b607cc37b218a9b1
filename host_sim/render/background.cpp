#include "host_sim/render/background.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace cfn::render::detail {
namespace {

bool g_force_scalar = false;

float fog_alpha(const BackgroundFrame& f, double distance_m) {
  const double x = distance_m / f.env->visibility_m * 128.0;
  return x >= 1024.0 ? f.fog_lut[1024] : f.fog_lut[static_cast<std::size_t>(x)];
}

// Per-frame constants of both builds.
struct Consts {
  cv::Vec3d sun_core{235, 250, 255};
  cv::Vec3d outside_fogged;
  cv::Vec3d cloud_colour;
  bool clouds;
  explicit Consts(const BackgroundFrame& f)
      : outside_fogged(lerp(f.env->outside_ground, f.env->fog_colour, 0.5 * (1 + f.env->sky_fog))),
        cloud_colour(lerp(f.env->sky_horizon, cv::Vec3d(245, 245, 245), 0.6)),
        clouds(f.clouds != nullptr && !f.clouds->empty()) {}
};

// Pixels [x_begin, w) of row y, the ray starting at (rx, ry, rz) for pixel x_begin.
void row_scalar(const BackgroundFrame& f, const Consts& k0, int y, int x_begin, int w, double rx, double ry,
                double rz, const std::uint8_t* covered, cv::Vec3b* px, std::uint8_t* mask, float* fog, FieldBox& box) {
  const Environment& env = *f.env;
  const Eigen::Vector3d& C = f.centre;
  const Eigen::Vector3d& dx = f.dx;
  const double fx0 = f.field_x_min, fx1 = f.field_x_max, fy0 = f.field_y_min, fy1 = f.field_y_max;
  for (int x = x_begin; x < w; ++x, rx += dx.x(), ry += dx.y(), rz += dx.z()) {
    const bool hidden = covered != nullptr && covered[x] != 0;
    if (rz < -1e-9) {
      if (C.z() <= 0) {  // under the ground plane: only ground to see
        if (!hidden) px[x] = k0.outside_fogged;
        continue;
      }
      const double t = -C.z() / rz;
      const double gxw = C.x() + t * rx, gyw = C.y() + t * ry;
      if (gxw >= fx0 && gxw <= fx1 && gyw >= fy0 && gyw <= fy1) {
        if (!hidden) {
          mask[x] = 255;
          fog[x] = fog_alpha(f, t * std::sqrt(rx * rx + ry * ry + rz * rz));
        }
        box.x0 = std::min(box.x0, x); box.x1 = std::max(box.x1, x);
        box.y0 = std::min(box.y0, y); box.y1 = std::max(box.y1, y);
      } else if (!hidden) {
        px[x] = k0.outside_fogged;
      }
      continue;
    }
    if (hidden) continue;
    const double len = std::sqrt(rx * rx + ry * ry + rz * rz);
    const double s = std::min(1.0, std::max(0.0, rz / len));
    const double k = 1.0 - (1.0 - s) * (1.0 - s) * (1.0 - s);
    cv::Vec3d c = lerp(env.sky_horizon, env.sky_zenith, k);
    if (k0.clouds && rz > 1e-3) {
      const double r = (f.cloud_height_m - C.z()) / rz;
      // Bilinear lookup in the tiling cloud layer.
      const double u = (C.x() + r * rx) * f.cloud_scale, v = (C.y() + r * ry) * f.cloud_scale;
      const double fu = std::floor(u), fv = std::floor(v);
      const double au = u - fu, av = v - fv;
      const int u0 = static_cast<int>(static_cast<long long>(fu) & 255), v0 = static_cast<int>(static_cast<long long>(fv) & 255);
      const int u1 = (u0 + 1) & 255, v1 = (v0 + 1) & 255;
      const float* row0 = f.clouds->ptr<float>(v0);
      const float* row1 = f.clouds->ptr<float>(v1);
      const double cover_raw = (row0[u0] * (1 - au) + row0[u1] * au) * (1 - av) + (row1[u0] * (1 - au) + row1[u1] * au) * av;
      const double cover = cover_raw * std::min(1.0, s * 6.0);
      c = lerp(c, k0.cloud_colour * (1.0 - 0.25 * cover), cover * 0.85);
    }
    if (env.sun_disc) {
      const double cs = (rx * env.sun_dir.x() + ry * env.sun_dir.y() + rz * env.sun_dir.z()) / len;
      if (cs > f.cos_sun_disc) {
        c = k0.sun_core;
      } else {
        const double glow = std::exp((cs - 1.0) * 14.0);
        c = lerp(c, env.sun_colour, 0.85 * glow);
      }
    }
    px[x] = lerp(c, env.fog_colour, env.sky_fog);
  }
}

#if defined(__x86_64__)
// Four pixels at a time. Each line below is the scalar loop's operation on four lanes, in the
// scalar loop's order; comparisons become lane masks and the branches blends of both sides.
// The ray is still stepped one pixel at a time (the same running sums), the exponential of the
// sun's glow is libm's per lane, and a field pixel's fog weight comes from the same table.
__attribute__((target("avx2"))) void row_avx2(const BackgroundFrame& f, const Consts& k0, int y, int w,
                                              double rx, double ry, double rz, const std::uint8_t* covered,
                                              cv::Vec3b* px, std::uint8_t* mask, float* fog, FieldBox& box) {
  const Environment& env = *f.env;
  const Eigen::Vector3d& C = f.centre;
  const Eigen::Vector3d& dx = f.dx;
  const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
  const __m256d cx = _mm256_set1_pd(C.x()), cy = _mm256_set1_pd(C.y());
  const __m256d neg_cz = _mm256_set1_pd(-C.z());
  const __m256d fx0 = _mm256_set1_pd(f.field_x_min), fx1 = _mm256_set1_pd(f.field_x_max);
  const __m256d fy0 = _mm256_set1_pd(f.field_y_min), fy1 = _mm256_set1_pd(f.field_y_max);
  const __m256d ground_below = _mm256_set1_pd(-1e-9);
  const bool under_ground = C.z() <= 0;
  const bool sun = env.sun_disc;
  __m256d hz[3], dz[3], fogc[3], cloud[3], sunc[3], sun_core[3], outside[3];
  for (int i = 0; i < 3; ++i) {
    hz[i] = _mm256_set1_pd(env.sky_horizon[i]);
    dz[i] = _mm256_set1_pd(env.sky_zenith[i] - env.sky_horizon[i]);
    fogc[i] = _mm256_set1_pd(env.fog_colour[i]);
    cloud[i] = _mm256_set1_pd(k0.cloud_colour[i]);
    sunc[i] = _mm256_set1_pd(env.sun_colour[i]);
    sun_core[i] = _mm256_set1_pd(k0.sun_core[i]);
    outside[i] = _mm256_set1_pd(k0.outside_fogged[i]);
  }
  const __m256d sky_fog = _mm256_set1_pd(env.sky_fog);
  const __m256d sdx = _mm256_set1_pd(env.sun_dir.x()), sdy = _mm256_set1_pd(env.sun_dir.y()),
                sdz = _mm256_set1_pd(env.sun_dir.z());
  const __m256d cos_disc = _mm256_set1_pd(f.cos_sun_disc);
  const __m256d cloud_h = _mm256_set1_pd(f.cloud_height_m - C.z());
  const __m256d cloud_scale = _mm256_set1_pd(f.cloud_scale);
  const __m256d cloud_above = _mm256_set1_pd(1e-3);
  const float* clouds = k0.clouds ? f.clouds->ptr<float>(0) : nullptr;
  const int cloud_stride = k0.clouds ? static_cast<int>(f.clouds->step1()) : 0;
  // 255: the largest byte (the colours' clamp) and the cloud layer's texel wrap (& 255).
  const __m128i low8 = _mm_set1_epi32(255), zero_i = _mm_setzero_si128();
  const __m128i interleave = _mm_setr_epi8(0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11, -1, -1, -1, -1);
  const __m256d visibility = _mm256_set1_pd(env.visibility_m), lut_scale = _mm256_set1_pd(128.0);
  const __m256d lut_last = _mm256_set1_pd(1024.0);

  int x = 0;
  for (; x + 4 <= w; x += 4) {
    alignas(32) double lane_x[4], lane_y[4], lane_z[4];
    for (int i = 0; i < 4; ++i, rx += dx.x(), ry += dx.y(), rz += dx.z()) {
      lane_x[i] = rx;
      lane_y[i] = ry;
      lane_z[i] = rz;
    }
    const __m256d vx = _mm256_load_pd(lane_x), vy = _mm256_load_pd(lane_y), vz = _mm256_load_pd(lane_z);
    const __m256d ground = _mm256_cmp_pd(vz, ground_below, _CMP_LT_OQ);
    const int ground_lanes = _mm256_movemask_pd(ground);

    // The field: where the ray meets z = 0 inside the field's rectangle.
    __m256d field = _mm256_setzero_pd();
    __m256d t = _mm256_setzero_pd();
    if (!under_ground && ground_lanes != 0) {
      t = _mm256_div_pd(neg_cz, vz);
      const __m256d gx = _mm256_add_pd(cx, _mm256_mul_pd(t, vx)), gy = _mm256_add_pd(cy, _mm256_mul_pd(t, vy));
      field = _mm256_and_pd(ground, _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(gx, fx0, _CMP_GE_OQ), _mm256_cmp_pd(gx, fx1, _CMP_LE_OQ)),
                                                  _mm256_and_pd(_mm256_cmp_pd(gy, fy0, _CMP_GE_OQ), _mm256_cmp_pd(gy, fy1, _CMP_LE_OQ))));
    }
    const int field_lanes = _mm256_movemask_pd(field);
    // Lanes under a polygon drawn before this pass: the field test still counts them (the
    // ground's box does not depend on what covers it), nothing else is computed or stored.
    int hidden_lanes = 0;
    if (covered != nullptr) {
      std::uint32_t bytes;
      std::memcpy(&bytes, covered + x, 4);
      hidden_lanes = (bytes & 0xFFu ? 1 : 0) | (bytes & 0xFF00u ? 2 : 0) | (bytes & 0xFF0000u ? 4 : 0) | (bytes & 0xFF000000u ? 8 : 0);
    }
    const int painted_lanes = ~(field_lanes | hidden_lanes) & 0xF;  // lanes whose colour this pass stores
    const int fogged_lanes = field_lanes & ~hidden_lanes;            // field lanes the ground will draw
    // The ray's length, for the sky's colour and the field's fog; neither is needed under a polygon.
    const bool sky_seen = painted_lanes != 0 && ground_lanes != 0xF;
    const __m256d len = sky_seen || fogged_lanes != 0
                            ? _mm256_sqrt_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(vx, vx), _mm256_mul_pd(vy, vy)), _mm256_mul_pd(vz, vz)))
                            : zero;

    __m256d c[3];
    if (painted_lanes == 0) {
      // Nothing of this pass's colour is seen: every lane is field or covered.
    } else if (sky_seen) {
      // The sky. Lanes of the ground compute it too and are blended away below.
      const __m256d s = _mm256_min_pd(_mm256_max_pd(_mm256_div_pd(vz, len), zero), one);
      const __m256d m = _mm256_sub_pd(one, s);
      const __m256d k = _mm256_sub_pd(one, _mm256_mul_pd(_mm256_mul_pd(m, m), m));
      for (int i = 0; i < 3; ++i) c[i] = _mm256_add_pd(hz[i], _mm256_mul_pd(dz[i], k));
      if (clouds) {
        const __m256d cl = _mm256_cmp_pd(vz, cloud_above, _CMP_GT_OQ);
        if (_mm256_movemask_pd(cl)) {
          const __m256d r = _mm256_div_pd(cloud_h, vz);
          const __m256d u = _mm256_mul_pd(_mm256_add_pd(cx, _mm256_mul_pd(r, vx)), cloud_scale);
          const __m256d v = _mm256_mul_pd(_mm256_add_pd(cy, _mm256_mul_pd(r, vy)), cloud_scale);
          const __m256d fu = _mm256_floor_pd(u), fv = _mm256_floor_pd(v);
          const __m256d au = _mm256_sub_pd(u, fu), av = _mm256_sub_pd(v, fv);
          // Lanes without clouds may hold any value; keep their texel indices in range by
          // masking them to 0 before the look-up (their result is blended away).
          const __m256d fu_safe = _mm256_and_pd(fu, cl), fv_safe = _mm256_and_pd(fv, cl);
          // The floors are whole numbers well inside int32 (|u|, |v| < 2^31 texels), so their
          // low 8 bits are those of the scalar loop's long long.
          const __m128i u0 = _mm_and_si128(_mm256_cvttpd_epi32(fu_safe), low8);
          const __m128i v0 = _mm_and_si128(_mm256_cvttpd_epi32(fv_safe), low8);
          const __m128i u1 = _mm_and_si128(_mm_add_epi32(u0, _mm_set1_epi32(1)), low8);
          const __m128i v1 = _mm_and_si128(_mm_add_epi32(v0, _mm_set1_epi32(1)), low8);
          const __m128i stride = _mm_set1_epi32(cloud_stride);
          const __m128i row0 = _mm_mullo_epi32(v0, stride), row1 = _mm_mullo_epi32(v1, stride);
          const __m256d t00 = _mm256_cvtps_pd(_mm_i32gather_ps(clouds, _mm_add_epi32(row0, u0), 4));
          const __m256d t01 = _mm256_cvtps_pd(_mm_i32gather_ps(clouds, _mm_add_epi32(row0, u1), 4));
          const __m256d t10 = _mm256_cvtps_pd(_mm_i32gather_ps(clouds, _mm_add_epi32(row1, u0), 4));
          const __m256d t11 = _mm256_cvtps_pd(_mm_i32gather_ps(clouds, _mm_add_epi32(row1, u1), 4));
          const __m256d nau = _mm256_sub_pd(one, au), nav = _mm256_sub_pd(one, av);
          const __m256d top = _mm256_add_pd(_mm256_mul_pd(t00, nau), _mm256_mul_pd(t01, au));
          const __m256d bottom = _mm256_add_pd(_mm256_mul_pd(t10, nau), _mm256_mul_pd(t11, au));
          const __m256d cover_raw = _mm256_add_pd(_mm256_mul_pd(top, nav), _mm256_mul_pd(bottom, av));
          const __m256d cover = _mm256_mul_pd(cover_raw, _mm256_min_pd(_mm256_mul_pd(s, _mm256_set1_pd(6.0)), one));
          const __m256d shade = _mm256_sub_pd(one, _mm256_mul_pd(_mm256_set1_pd(0.25), cover));
          const __m256d weight = _mm256_mul_pd(cover, _mm256_set1_pd(0.85));
          for (int i = 0; i < 3; ++i) {
            const __m256d target = _mm256_mul_pd(cloud[i], shade);
            const __m256d mixed = _mm256_add_pd(c[i], _mm256_mul_pd(_mm256_sub_pd(target, c[i]), weight));
            c[i] = _mm256_blendv_pd(c[i], mixed, cl);
          }
        }
      }
      if (sun) {
        const __m256d dot = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(vx, sdx), _mm256_mul_pd(vy, sdy)), _mm256_mul_pd(vz, sdz));
        const __m256d cs = _mm256_div_pd(dot, len);
        const __m256d disc = _mm256_cmp_pd(cs, cos_disc, _CMP_GT_OQ);
        alignas(32) double arg[4], glow[4];
        _mm256_store_pd(arg, _mm256_mul_pd(_mm256_sub_pd(cs, one), _mm256_set1_pd(14.0)));
        for (int i = 0; i < 4; ++i) glow[i] = std::exp(arg[i]);
        const __m256d weight = _mm256_mul_pd(_mm256_set1_pd(0.85), _mm256_load_pd(glow));
        for (int i = 0; i < 3; ++i) {
          const __m256d mixed = _mm256_add_pd(c[i], _mm256_mul_pd(_mm256_sub_pd(sunc[i], c[i]), weight));
          c[i] = _mm256_blendv_pd(mixed, sun_core[i], disc);
        }
      }
      for (int i = 0; i < 3; ++i) {
        c[i] = _mm256_add_pd(c[i], _mm256_mul_pd(_mm256_sub_pd(fogc[i], c[i]), sky_fog));
        c[i] = _mm256_blendv_pd(c[i], outside[i], ground);  // the ground outside the field
      }
    } else {
      for (int i = 0; i < 3; ++i) c[i] = outside[i];
    }

    if (painted_lanes != 0) {
      // Round to nearest (cvRound) and saturate to a byte, as cv::saturate_cast<uchar>; then
      // interleave the channels into four pixels (12 bytes).
      __m128i q[3];
      for (int i = 0; i < 3; ++i) q[i] = _mm_min_epi32(_mm_max_epi32(_mm256_cvtpd_epi32(c[i]), zero_i), low8);
      const __m128i bytes = _mm_packus_epi16(_mm_packus_epi32(q[0], q[1]), _mm_packus_epi32(q[2], zero_i));
      alignas(16) std::uint8_t pixels[16];
      _mm_store_si128(reinterpret_cast<__m128i*>(pixels), _mm_shuffle_epi8(bytes, interleave));
      std::uint8_t* out = reinterpret_cast<std::uint8_t*>(px) + 3 * x;  // a row of cv::Vec3b: packed bytes
      if (painted_lanes == 0xF) {
        std::memcpy(out, pixels, 12);
      } else {
        for (int i = 0; i < 4; ++i) {
          if (painted_lanes >> i & 1) std::memcpy(out + 3 * i, pixels + 3 * i, 3);
        }
      }
    }
    if (fogged_lanes) {
      // The field's fog weight from the same table: index floor(distance / visibility * 128),
      // the last entry from 1024 on (other lanes read it too, and are not stored).
      const __m256d at = _mm256_mul_pd(_mm256_div_pd(_mm256_mul_pd(t, len), visibility), lut_scale);
      const __m256d index = _mm256_blendv_pd(lut_last, at, _mm256_and_pd(field, _mm256_cmp_pd(at, lut_last, _CMP_LT_OQ)));
      const __m128 weight = _mm_i32gather_ps(f.fog_lut, _mm256_cvttpd_epi32(index), 4);
      const __m128i lanes = _mm_setr_epi32(-(fogged_lanes & 1), -(fogged_lanes >> 1 & 1), -(fogged_lanes >> 2 & 1),
                                           -(fogged_lanes >> 3 & 1));
      _mm_maskstore_ps(fog + x, lanes, weight);
      // The mask row starts zeroed, so the other lanes' zeros change nothing.
      const std::uint32_t word = (fogged_lanes & 1 ? 0xFFu : 0u) | (fogged_lanes & 2 ? 0xFF00u : 0u) |
                                 (fogged_lanes & 4 ? 0xFF0000u : 0u) | (fogged_lanes & 8 ? 0xFF000000u : 0u);
      std::memcpy(mask + x, &word, 4);
    }
    if (field_lanes) {
      box.x0 = std::min(box.x0, x + __builtin_ctz(static_cast<unsigned>(field_lanes)));
      box.x1 = std::max(box.x1, x + 31 - __builtin_clz(static_cast<unsigned>(field_lanes)));
      box.y0 = std::min(box.y0, y);
      box.y1 = std::max(box.y1, y);
    }
  }
  row_scalar(f, k0, y, x, w, rx, ry, rz, covered, px, mask, fog, box);
}
#endif

}  // namespace

void force_scalar_background(bool on) { g_force_scalar = on; }

bool background_uses_avx2() {
#if defined(__x86_64__)
  return !g_force_scalar && __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

FieldBox draw_background(const BackgroundFrame& f, const cv::Mat* covered, cv::Mat& img, cv::Mat& mask, cv::Mat& fog) {
  const Consts k0(f);
  FieldBox box{img.cols, -1, img.rows, -1};
  const bool avx2 = background_uses_avx2();
  for (int y = 0; y < img.rows; ++y) {
    auto* px = img.ptr<cv::Vec3b>(y);
    auto* m = mask.ptr<std::uint8_t>(y);
    auto* fg = fog.ptr<float>(y);
    const std::uint8_t* cov = covered != nullptr ? covered->ptr<std::uint8_t>(y) : nullptr;
    // Stepping the ray along the row: d = d0 + y * dy + x * dx.
    const double rx = f.d0.x() + f.dy.x() * y, ry = f.d0.y() + f.dy.y() * y, rz = f.d0.z() + f.dy.z() * y;
#if defined(__x86_64__)
    if (avx2) {
      row_avx2(f, k0, y, img.cols, rx, ry, rz, cov, px, m, fg, box);
      continue;
    }
#endif
    row_scalar(f, k0, y, 0, img.cols, rx, ry, rz, cov, px, m, fg, box);
  }
  return box;
}

}  // namespace cfn::render::detail
