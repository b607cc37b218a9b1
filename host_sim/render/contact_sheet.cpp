#include "host_sim/render/contact_sheet.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <string>

namespace cfn::render {

namespace {
constexpr int kGap = 8;
constexpr int kLabelHeight = 26;
const cv::Scalar kBackground(32, 32, 32);
const cv::Scalar kText(235, 235, 235);
}  // namespace

cv::Mat make_contact_sheet(const Scene& scene, const Pose& pose, const ContactSheetOptions& o) {
  if (o.tile_width < 16 || o.tile_height < 12) throw RenderError("ContactSheetOptions.tile_width/tile_height too small");
  if (o.gray_scale < 1 || o.gray_scale > 8) throw RenderError("ContactSheetOptions.gray_scale must be in [1, 8]");
  if (o.columns < 1 || o.columns > 8) throw RenderError("ContactSheetOptions.columns must be in [1, 8]");
  const CameraParams net{};  // the network's view: 64 x 48
  CameraParams big = net;
  big.width = o.tile_width;
  big.height = o.tile_height;
  big.supersample = 2;
  const int gw = net.width * o.gray_scale, gh = net.height * o.gray_scale;
  const int tile_w = o.tile_width + kGap + gw;
  const int tile_h = kLabelHeight + std::max(o.tile_height, gh);
  const int rows = (static_cast<int>(kAllConditions.size()) + o.columns - 1) / o.columns;
  cv::Mat sheet(kGap + rows * (tile_h + kGap), kGap + o.columns * (tile_w + kGap), CV_8UC3, kBackground);
  for (std::size_t i = 0; i < kAllConditions.size(); ++i) {
    const Condition c = kAllConditions[i];
    const int x = kGap + static_cast<int>(i % o.columns) * (tile_w + kGap);
    const int y = kGap + static_cast<int>(i / o.columns) * (tile_h + kGap);
    const Camera colour_cam(scene, big, c, o.seed);
    const Camera net_cam(scene, net, c, o.seed);
    colour_cam.render_color(pose.position_m, pose.attitude, o.t_s)
        .copyTo(sheet(cv::Rect(x, y + kLabelHeight, o.tile_width, o.tile_height)));
    cv::Mat gray = net_cam.render_gray(pose.position_m, pose.attitude, o.t_s), gray_big, gray_bgr;
    cv::resize(gray, gray_big, cv::Size(gw, gh), 0, 0, cv::INTER_NEAREST);
    cv::cvtColor(gray_big, gray_bgr, cv::COLOR_GRAY2BGR);
    gray_bgr.copyTo(sheet(cv::Rect(x + o.tile_width + kGap, y + kLabelHeight, gw, gh)));
    cv::putText(sheet, std::string(condition_name(c)), cv::Point(x + 2, y + 19), cv::FONT_HERSHEY_SIMPLEX, 0.62,
                kText, 1, cv::LINE_AA);
    cv::putText(sheet, "network view 64x48 gray (x" + std::to_string(o.gray_scale) + ")",
                cv::Point(x + o.tile_width + kGap, y + kLabelHeight + gh + 16), cv::FONT_HERSHEY_SIMPLEX, 0.38,
                kText, 1, cv::LINE_AA);
  }
  return sheet;
}

void write_contact_sheet(const std::string& png_path, const Scene& scene, const Pose& pose,
                         const ContactSheetOptions& options) {
  const cv::Mat sheet = make_contact_sheet(scene, pose, options);
  bool ok = false;
  try {
    ok = cv::imwrite(png_path, sheet, {cv::IMWRITE_PNG_COMPRESSION, 9});
  } catch (const cv::Exception& e) {
    throw RenderError("cannot write contact sheet '" + png_path + "': " + e.what());
  }
  if (!ok) throw RenderError("cannot write contact sheet '" + png_path + "' (directory missing or not writable?)");
}

}  // namespace cfn::render
