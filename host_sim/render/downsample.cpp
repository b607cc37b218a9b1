#include "host_sim/render/downsample.hpp"

#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <vector>

namespace cfn::render::detail {

void downsample_area(const cv::Mat& src, int factor, cv::Mat& dst) {
  CV_Assert(src.type() == CV_8UC3 && factor >= 2 && src.cols % factor == 0 && src.rows % factor == 0);
  const cv::Size size(src.cols / factor, src.rows / factor);
  if (factor == 2) {
    cv::resize(src, dst, size, 0, 0, cv::INTER_AREA);
    return;
  }
  dst.create(size, CV_8UC3);
  const float scale = 1.f / static_cast<float>(factor * factor);  // OpenCV's 1.f / area
  const int values = size.width * 3;
  thread_local std::vector<int> sums;
  sums.assign(static_cast<std::size_t>(values), 0);
  for (int y = 0; y < size.height; ++y) {
    for (int k = 0; k < factor; ++k) {
      const std::uint8_t* row = src.ptr<std::uint8_t>(y * factor + k);
      for (int x = 0; x < size.width; ++x) {
        const std::uint8_t* block = row + 3 * factor * x;
        int* s = sums.data() + 3 * x;
        for (int j = 0; j < factor; ++j) {
          s[0] += block[3 * j];
          s[1] += block[3 * j + 1];
          s[2] += block[3 * j + 2];
        }
      }
    }
    std::uint8_t* out = dst.ptr<std::uint8_t>(y);
    for (int i = 0; i < values; ++i) {
      out[i] = cv::saturate_cast<std::uint8_t>(static_cast<float>(sums[static_cast<std::size_t>(i)]) * scale);
      sums[static_cast<std::size_t>(i)] = 0;
    }
  }
}

}  // namespace cfn::render::detail
