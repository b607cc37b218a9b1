#include "host_sim/render/ground_warp.hpp"

#include <algorithm>
#include <climits>
#include <cstring>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace cfn::render::detail {
namespace {

bool g_force_scalar = false;

#if defined(__x86_64__)
// OpenCV's scalar tail: std::min/std::max (a NaN product gives INT_MAX), round half to even.
inline std::int32_t to_fixed_scalar(double v) {
  const double clamped = std::max(static_cast<double>(INT_MIN), std::min(static_cast<double>(INT_MAX), v));
  return _mm_cvtsd_si32(_mm_set_sd(clamped));
}

// Columns [0, x1_end) of one block, four at a time: the ops of OpenCV's SSE4.1 loop,
// lane by lane (minpd/maxpd with the bound first, cvtpd2dq), no fused multiply-add.
__attribute__((target("avx2"))) void block_avx2(const double* m, double X0, double Y0, double W0, int x1_end,
                                                std::int32_t* X, std::int32_t* Y) {
  const __m256d m0 = _mm256_set1_pd(m[0]), m3 = _mm256_set1_pd(m[3]), m6 = _mm256_set1_pd(m[6]);
  const __m256d x0 = _mm256_set1_pd(X0), y0 = _mm256_set1_pd(Y0), w0 = _mm256_set1_pd(W0);
  const __m256d tab = _mm256_set1_pd(32.0), zero = _mm256_setzero_pd();
  const __m256d int_max = _mm256_set1_pd(static_cast<double>(INT_MAX)), int_min = _mm256_set1_pd(static_cast<double>(INT_MIN));
  __m256d x1 = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
  const __m256d four = _mm256_set1_pd(4.0);
  for (int i = 0; i < x1_end; i += 4) {
    __m256d w = _mm256_add_pd(_mm256_mul_pd(m6, x1), w0);
    w = _mm256_andnot_pd(_mm256_cmp_pd(w, zero, _CMP_EQ_OQ), _mm256_div_pd(tab, w));
    const __m256d fx = _mm256_max_pd(int_min, _mm256_min_pd(int_max, _mm256_mul_pd(_mm256_add_pd(x0, _mm256_mul_pd(m0, x1)), w)));
    const __m256d fy = _mm256_max_pd(int_min, _mm256_min_pd(int_max, _mm256_mul_pd(_mm256_add_pd(y0, _mm256_mul_pd(m3, x1)), w)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(X + i), _mm256_cvtpd_epi32(fx));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(Y + i), _mm256_cvtpd_epi32(fy));
    x1 = _mm256_add_pd(x1, four);
  }
}

// Eight bilinear samples at fixed-point positions (X, Y) into 24 bytes of `out` (and up to 8
// bytes after them): the same integer sums as sample(). A tap pair (x, x + 1) of one texture row
// is one 64-bit gather lane (both texels' six bytes and two more), so a row of taps is two
// gathers of four and the eight pixels take four gathers, half the elements of one 32-bit
// gather per tap (AMD's gathers cost per element). Where the pair is clamped to one texel (the
// texture's left and right edges) both taps take the first texel's bytes. The pixels are
// computed in the order 0 4 1 5 2 6 3 7 (how the two halves' lanes interleave) and put back in
// order at the end. Each channel is two vpmaddwd of (tap, tap) x (weight, weight) pairs.
__attribute__((target("avx2"))) void samples8_avx2(const std::uint8_t* base, int step, int cols, int rows,
                                                   const std::int32_t* X, const std::int32_t* Y, std::uint8_t* out) {
  const __m256i xv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(X));
  const __m256i yv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(Y));
  const __m256i short_min = _mm256_set1_epi32(-32768), short_max = _mm256_set1_epi32(32767);
  const __m256i zero = _mm256_setzero_si256(), one = _mm256_set1_epi32(1), frac = _mm256_set1_epi32(31);
  const __m256i sx = _mm256_max_epi32(short_min, _mm256_min_epi32(short_max, _mm256_srai_epi32(xv, 5)));
  const __m256i sy = _mm256_max_epi32(short_min, _mm256_min_epi32(short_max, _mm256_srai_epi32(yv, 5)));
  const __m256i x_hi = _mm256_set1_epi32(cols - 1), y_hi = _mm256_set1_epi32(rows - 1);
  const __m256i xa = _mm256_max_epi32(zero, _mm256_min_epi32(x_hi, sx));
  const __m256i xb = _mm256_max_epi32(zero, _mm256_min_epi32(x_hi, _mm256_add_epi32(sx, one)));
  const __m256i ya = _mm256_max_epi32(zero, _mm256_min_epi32(y_hi, sy));
  const __m256i yb = _mm256_max_epi32(zero, _mm256_min_epi32(y_hi, _mm256_add_epi32(sy, one)));
  const __m256i stepv = _mm256_set1_epi32(step);
  const __m256i ca = _mm256_add_epi32(xa, _mm256_add_epi32(xa, xa));
  const __m256i at_a = _mm256_add_epi32(_mm256_mullo_epi32(ya, stepv), ca);
  const __m256i at_b = _mm256_add_epi32(_mm256_mullo_epi32(yb, stepv), ca);
  const long long* b = reinterpret_cast<const long long*>(base);
  // Pixels 0-3 and 4-7 of each texture row: [b g r b' g' r' . .] per 64-bit lane.
  const __m256i a_lo = _mm256_i32gather_epi64(b, _mm256_castsi256_si128(at_a), 1);
  const __m256i a_hi = _mm256_i32gather_epi64(b, _mm256_extracti128_si256(at_a, 1), 1);
  const __m256i b_lo = _mm256_i32gather_epi64(b, _mm256_castsi256_si128(at_b), 1);
  const __m256i b_hi = _mm256_i32gather_epi64(b, _mm256_extracti128_si256(at_b, 1), 1);
  // The interleaved order 0 4 1 5 2 6 3 7 of the lanes below, for the per-pixel values.
  const __m256i interleaved = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
  // Per 64-bit lane, the byte shuffle of channel 0 into a 32-bit word (tap x, 0, tap x + 1, 0):
  // bytes 0 and 3 of the lane, or 0 and 0 where the pair is one clamped texel (xa == xb).
  const __m256i pair_ctrl = _mm256_setr_epi8(0, -128, 3, -128, -128, -128, -128, -128, 8, -128, 11, -128, -128, -128, -128, -128,
                                             0, -128, 3, -128, -128, -128, -128, -128, 8, -128, 11, -128, -128, -128, -128, -128);
  const __m256i same_ctrl = _mm256_setr_epi8(0, -128, 0, -128, -128, -128, -128, -128, 8, -128, 8, -128, -128, -128, -128, -128,
                                             0, -128, 0, -128, -128, -128, -128, -128, 8, -128, 8, -128, -128, -128, -128, -128);
  const __m256i clamped = _mm256_cmpeq_epi32(xa, xb);  // pixel order; widened below to the gathers' lanes
  const __m256i ctrl_lo0 = _mm256_blendv_epi8(pair_ctrl, same_ctrl, _mm256_cvtepi32_epi64(_mm256_castsi256_si128(clamped)));
  const __m256i ctrl_hi0 = _mm256_blendv_epi8(pair_ctrl, same_ctrl, _mm256_cvtepi32_epi64(_mm256_extracti128_si256(clamped, 1)));
  const __m256i ax = _mm256_permutevar8x32_epi32(_mm256_and_si256(xv, frac), interleaved);
  const __m256i ay = _mm256_permutevar8x32_epi32(_mm256_and_si256(yv, frac), interleaved);
  const __m256i full = _mm256_set1_epi32(32);
  const __m256i nax = _mm256_sub_epi32(full, ax), nay = _mm256_sub_epi32(full, ay);
  // Weight pairs in 16-bit halves: (w00, w01) and (w10, w11).
  const __m256i w00 = _mm256_mullo_epi32(nax, nay), w01 = _mm256_mullo_epi32(ax, nay);
  const __m256i w10 = _mm256_mullo_epi32(nax, ay), w11 = _mm256_mullo_epi32(ax, ay);
  const __m256i wa = _mm256_or_si256(w00, _mm256_slli_epi32(w01, 16));
  const __m256i wb = _mm256_or_si256(w10, _mm256_slli_epi32(w11, 16));
  const __m256i round = _mm256_set1_epi32(512);
  __m256i packed = zero;
  for (int c = 0; c < 3; ++c) {
    // Channel c: the shuffle's source bytes moved on by c (the -128 bytes stay negative: zero).
    const __m256i add = _mm256_setr_epi8(c, 0, c, 0, 0, 0, 0, 0, c, 0, c, 0, 0, 0, 0, 0, c, 0, c, 0, 0, 0, 0, 0, c, 0, c, 0, 0, 0, 0, 0);
    const __m256i ctrl_lo = _mm256_add_epi8(ctrl_lo0, add), ctrl_hi = _mm256_add_epi8(ctrl_hi0, add);
    // (tap x | tap x + 1 << 16) in the low 32 bits of each 64-bit lane; the halves merged.
    const __m256i pa = _mm256_or_si256(_mm256_shuffle_epi8(a_lo, ctrl_lo), _mm256_slli_epi64(_mm256_shuffle_epi8(a_hi, ctrl_hi), 32));
    const __m256i pb = _mm256_or_si256(_mm256_shuffle_epi8(b_lo, ctrl_lo), _mm256_slli_epi64(_mm256_shuffle_epi8(b_hi, ctrl_hi), 32));
    const __m256i sum = _mm256_add_epi32(_mm256_madd_epi16(pa, wa), _mm256_madd_epi16(pb, wb));
    const __m256i v = _mm256_srli_epi32(_mm256_add_epi32(sum, round), 10);
    packed = _mm256_or_si256(packed, _mm256_sll_epi32(v, _mm_cvtsi32_si128(8 * c)));
  }
  // Back in pixel order (lane 2k holds pixel k, lane 2k + 1 pixel k + 4), then four 3-byte
  // pixels in the low 12 bytes of each 128-bit half.
  packed = _mm256_permutevar8x32_epi32(packed, _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7));
  const __m256i squeeze = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
                                           0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
  const __m256i tight = _mm256_shuffle_epi8(packed, squeeze);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm256_castsi256_si128(tight));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 12), _mm256_extracti128_si256(tight, 1));
}

// 24 bytes of 8 BGR pixels <-> three planes of 8 bytes (the low 8 bytes of each result).
__attribute__((target("avx2"))) inline void split_bgr(__m128i lo, __m128i hi, __m128i* plane) {
  const __m128i lo_b = _mm_setr_epi8(0, 3, 6, 9, 12, 15, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i hi_b = _mm_setr_epi8(-1, -1, -1, -1, -1, -1, 2, 5, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i lo_g = _mm_setr_epi8(1, 4, 7, 10, 13, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i hi_g = _mm_setr_epi8(-1, -1, -1, -1, -1, 0, 3, 6, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i lo_r = _mm_setr_epi8(2, 5, 8, 11, 14, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i hi_r = _mm_setr_epi8(-1, -1, -1, -1, -1, 1, 4, 7, -1, -1, -1, -1, -1, -1, -1, -1);
  plane[0] = _mm_or_si128(_mm_shuffle_epi8(lo, lo_b), _mm_shuffle_epi8(hi, hi_b));
  plane[1] = _mm_or_si128(_mm_shuffle_epi8(lo, lo_g), _mm_shuffle_epi8(hi, hi_g));
  plane[2] = _mm_or_si128(_mm_shuffle_epi8(lo, lo_r), _mm_shuffle_epi8(hi, hi_r));
}

// The inverse: plane[c] byte i goes to byte 3 i + c; `lo` gets bytes 0-15, `hi` 16-23.
__attribute__((target("avx2"))) inline void join_bgr(const __m128i* plane, __m128i* lo, __m128i* hi) {
  // The three planes side by side: b0..b7 g0..g7 in one register, r0..r7 in another.
  const __m128i bg = _mm_unpacklo_epi64(plane[0], plane[1]);
  const __m128i r = plane[2];
  const __m128i lo_bg = _mm_setr_epi8(0, 8, -1, 1, 9, -1, 2, 10, -1, 3, 11, -1, 4, 12, -1, 5);
  const __m128i lo_r = _mm_setr_epi8(-1, -1, 0, -1, -1, 1, -1, -1, 2, -1, -1, 3, -1, -1, 4, -1);
  const __m128i hi_bg = _mm_setr_epi8(13, -1, 6, 14, -1, 7, 15, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i hi_r = _mm_setr_epi8(-1, 5, -1, -1, 6, -1, -1, 7, -1, -1, -1, -1, -1, -1, -1, -1);
  *lo = _mm_or_si128(_mm_shuffle_epi8(bg, lo_bg), _mm_shuffle_epi8(r, lo_r));
  *hi = _mm_or_si128(_mm_shuffle_epi8(bg, hi_bg), _mm_shuffle_epi8(r, hi_r));
}

__attribute__((target("avx2"))) void blend_avx2(const std::uint8_t* src, std::uint8_t* dst, const std::uint8_t* mask,
                                                const float* fog, const std::uint8_t* shadow, float shadow_gain,
                                                const cv::Vec3f& fog_colour, int n) {
  const __m256 one = _mm256_set1_ps(1.0f), gain = _mm256_set1_ps(shadow_gain);
  const __m256 fc[3] = {_mm256_set1_ps(fog_colour[0]), _mm256_set1_ps(fog_colour[1]), _mm256_set1_ps(fog_colour[2])};
  // Each mask byte to the three bytes of its pixel.
  const __m128i spread_lo = _mm_setr_epi8(0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4, 5);
  const __m128i spread_hi = _mm_setr_epi8(5, 5, 6, 6, 6, 7, 7, 7, -1, -1, -1, -1, -1, -1, -1, -1);
  int x = 0;
  for (; x + 8 <= n; x += 8) {
    const __m128i set = _mm_xor_si128(_mm_cmpeq_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(mask + x)), _mm_setzero_si128()),
                                      _mm_set1_epi8(-1));
    if (_mm_movemask_epi8(_mm_unpacklo_epi64(set, _mm_setzero_si128())) == 0) continue;
    const std::uint8_t* s = src + 3 * x;
    __m128i plane[3];
    split_bgr(_mm_loadu_si128(reinterpret_cast<const __m128i*>(s)), _mm_loadl_epi64(reinterpret_cast<const __m128i*>(s + 16)), plane);
    const __m256 f = _mm256_loadu_ps(fog + x);
    const __m256 keep = _mm256_sub_ps(one, f);
    __m256 lit = one;
    if (shadow) {
      const __m256 sh = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(shadow + x))));
      lit = _mm256_sub_ps(one, _mm256_mul_ps(gain, sh));
    }
    __m128i out[3];
    for (int c = 0; c < 3; ++c) {
      __m256 v = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(plane[c]));
      if (shadow) v = _mm256_mul_ps(v, lit);
      v = _mm256_add_ps(_mm256_mul_ps(v, keep), _mm256_mul_ps(fc[c], f));
      const __m256i q = _mm256_cvtps_epi32(v);  // round half to even, as cvRound
      const __m128i words = _mm_packs_epi32(_mm256_castsi256_si128(q), _mm256_extracti128_si256(q, 1));
      out[c] = _mm_packus_epi16(words, words);  // saturate to 0..255, as saturate_cast<uchar>
    }
    __m128i lo, hi;
    join_bgr(out, &lo, &hi);
    std::uint8_t* d = dst + 3 * x;
    const __m128i old_lo = _mm_loadu_si128(reinterpret_cast<const __m128i*>(d));
    const __m128i old_hi = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(d + 16));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(d), _mm_blendv_epi8(old_lo, lo, _mm_shuffle_epi8(set, spread_lo)));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(d + 16), _mm_blendv_epi8(old_hi, hi, _mm_shuffle_epi8(set, spread_hi)));
  }
  for (; x < n; ++x) {
    if (!mask[x]) continue;
    const cv::Vec3b v = blend_ground_pixel(cv::Vec3b(src[3 * x], src[3 * x + 1], src[3 * x + 2]), shadow != nullptr,
                                           shadow ? shadow[x] : 0, shadow_gain, fog[x], fog_colour);
    for (int k = 0; k < 3; ++k) dst[3 * x + k] = v[k];
  }
}
#endif

}  // namespace

void blend_ground_row(const std::uint8_t* src, std::uint8_t* dst, const std::uint8_t* mask, const float* fog,
                      const std::uint8_t* shadow, float shadow_gain, const cv::Vec3f& fog_colour, int n) {
#if defined(__x86_64__)
  CV_Assert(ground_warp_uses_avx2());
  blend_avx2(src, dst, mask, fog, shadow, shadow_gain, fog_colour, n);
#else
  (void)src, (void)dst, (void)mask, (void)fog, (void)shadow, (void)shadow_gain, (void)fog_colour, (void)n;
  CV_Error(cv::Error::StsNotImplemented, "blend_ground_row needs AVX2");
#endif
}

bool ground_warp_uses_avx2() {
#if defined(__x86_64__)
  return !g_force_scalar && __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

void force_scalar_ground_warp(bool on) { g_force_scalar = on; }

GroundWarp::GroundWarp(const cv::Mat& texture, const cv::Matx33d& to_image, int width, int height)
    : tex_(texture), width_(width) {
  CV_Assert(texture.type() == CV_8UC3 && width > 0 && height > 0 && texture.rows > 0 && texture.cols > 0);
  // The gathers read a texel and its right neighbour as eight bytes: the allocation goes on
  // for five bytes after the last texel.
  CV_Assert(texture.datalimit - (texture.ptr(texture.rows - 1) + 3 * texture.cols) >= 5);
  // and takes their offsets as 32-bit integers.
  CV_Assert(texture.step[0] * static_cast<std::size_t>(texture.rows) < static_cast<std::size_t>(INT_MAX));
  cv::Matx33d inverse;
  cv::invert(to_image, inverse);  // warpPerspective's inversion (DECOMP_LU)
  for (int i = 0; i < 9; ++i) m_[i] = inverse.val[i];
  constexpr int kBlock = 32;  // OpenCV's blocks: 32 x 32 pixels' worth, at most 16 rows high
  const int block_h = std::min(kBlock / 2, height);
  block_w_ = std::min(kBlock * kBlock / block_h, width);
}

void GroundWarp::row(int y, std::uint8_t* bgr, const std::uint8_t* mask) const {
#if defined(__x86_64__)
  // The row's positions, kept per thread: no allocation per frame (the camera's Scratch rule).
  thread_local std::vector<std::int32_t> xs, ys;
  xs.resize(static_cast<std::size_t>(width_));
  ys.resize(static_cast<std::size_t>(width_));
  row_positions(y, xs.data(), ys.data());
  const int step = static_cast<int>(tex_.step[0]);
  int x = 0;
  for (; x + 8 <= width_; x += 8) {
    if (mask != nullptr) {
      std::uint64_t group;
      std::memcpy(&group, mask + x, 8);
      if (group == 0) continue;  // no pixel of the eight is drawn
    }
    samples8_avx2(tex_.data, step, tex_.cols, tex_.rows, xs.data() + x, ys.data() + x, bgr + 3 * x);
  }
  for (; x < width_; ++x) {
    if (mask != nullptr && mask[x] == 0) continue;
    const cv::Vec3b v = sample(xs[static_cast<std::size_t>(x)], ys[static_cast<std::size_t>(x)]);
    for (int c = 0; c < 3; ++c) bgr[3 * x + c] = v[c];
  }
#else
  (void)y;
  (void)bgr;
  CV_Error(cv::Error::StsNotImplemented, "GroundWarp::row needs AVX2");
#endif
}

void GroundWarp::row_positions(int y, std::int32_t* X, std::int32_t* Y) const {
#if defined(__x86_64__)
  CV_Assert(ground_warp_uses_avx2());
  const double* m = m_;
  for (int x0 = 0; x0 < width_; x0 += block_w_) {
    const int bw = std::min(block_w_, width_ - x0);
    const double X0 = m[0] * x0 + m[1] * y + m[2];
    const double Y0 = m[3] * x0 + m[4] * y + m[5];
    const double W0 = m[6] * x0 + m[7] * y + m[8];
    const int vector_end = bw / 16 * 16;
    block_avx2(m, X0, Y0, W0, vector_end, X + x0, Y + x0);
    for (int x1 = vector_end; x1 < bw; ++x1) {
      double w = W0 + m[6] * x1;
      w = w != 0.0 ? 32.0 / w : 0.0;
      X[x0 + x1] = to_fixed_scalar((X0 + m[0] * x1) * w);
      Y[x0 + x1] = to_fixed_scalar((Y0 + m[3] * x1) * w);
    }
  }
#else
  (void)y;
  (void)X;
  (void)Y;
  CV_Error(cv::Error::StsNotImplemented, "GroundWarp::row_positions needs AVX2");
#endif
}

}  // namespace cfn::render::detail
