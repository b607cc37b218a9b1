#include "host_sim/render/downsample.hpp"

#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <cstring>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace cfn::render::detail {

void downsample_area(const cv::Mat& src, int factor, cv::Mat& dst) {
  CV_Assert(src.type() == CV_8UC3 && factor >= 2 && factor <= 8 && src.cols % factor == 0 && src.rows % factor == 0);
  const cv::Size size(src.cols / factor, src.rows / factor);
  if (factor == 2) {
    cv::resize(src, dst, size, 0, 0, cv::INTER_AREA);
    return;
  }
  dst.create(size, CV_8UC3);
  const float scale = 1.f / static_cast<float>(factor * factor);  // OpenCV's 1.f / area
  const int in_values = src.cols * 3, out_values = size.width * 3;
  // A block's column sums (at most 8 x 255), then its whole sums; integers, so the order of
  // the additions does not matter.
  thread_local std::vector<std::uint16_t> columns;
  thread_local std::vector<std::int32_t> sums;
  columns.resize(static_cast<std::size_t>(in_values));
  sums.resize(static_cast<std::size_t>(out_values));
  for (int y = 0; y < size.height; ++y) {
    std::uint16_t* col = columns.data();
    const std::uint8_t* first = src.ptr<std::uint8_t>(y * factor);
    for (int i = 0; i < in_values; ++i) col[i] = first[i];
    for (int k = 1; k < factor; ++k) {
      const std::uint8_t* row = src.ptr<std::uint8_t>(y * factor + k);
      for (int i = 0; i < in_values; ++i) col[i] = static_cast<std::uint16_t>(col[i] + row[i]);
    }
    std::int32_t* sum = sums.data();
    for (int x = 0; x < size.width; ++x) {
      const std::uint16_t* block = col + 3 * factor * x;
      std::int32_t b = 0, g = 0, r = 0;
      for (int j = 0; j < factor; ++j) {
        b += block[3 * j];
        g += block[3 * j + 1];
        r += block[3 * j + 2];
      }
      sum[3 * x] = b;
      sum[3 * x + 1] = g;
      sum[3 * x + 2] = r;
    }
    // saturate_cast<uchar>(sum * scale): the float product rounded half to even, clamped.
    std::uint8_t* out = dst.ptr<std::uint8_t>(y);
    int i = 0;
#if defined(__SSE2__)
    const __m128 scale4 = _mm_set1_ps(scale);
    for (; i + 4 <= out_values; i += 4) {
      const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(sum + i));
      const __m128i rounded = _mm_cvtps_epi32(_mm_mul_ps(_mm_cvtepi32_ps(v), scale4));
      const __m128i bytes = _mm_packus_epi16(_mm_packs_epi32(rounded, rounded), _mm_setzero_si128());
      const int word = _mm_cvtsi128_si32(bytes);
      std::memcpy(out + i, &word, 4);
    }
#endif
    for (; i < out_values; ++i) out[i] = cv::saturate_cast<std::uint8_t>(static_cast<float>(sum[i]) * scale);
  }
}

}  // namespace cfn::render::detail
