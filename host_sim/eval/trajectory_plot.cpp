#include "host_sim/eval/trajectory_plot.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cfn::eval {
namespace {

constexpr int kPixelsPerMetre = 8;
constexpr int kMarginPx = 40;
constexpr int kLegendPx = 90;

struct View {
  double x_min, y_max;
  cv::Point to_px(const Eigen::Vector3d& p) const {
    return {kMarginPx + static_cast<int>(std::lround((p.x() - x_min) * kPixelsPerMetre)),
            kMarginPx + static_cast<int>(std::lround((y_max - p.y()) * kPixelsPerMetre))};
  }
};

cv::Scalar speed_colour(double speed, double v_max) {
  const double f = std::clamp(speed / v_max, 0.0, 1.0);
  cv::Mat one(1, 1, CV_8UC1, cv::Scalar(static_cast<int>(std::lround(f * 255.0))));
  cv::Mat rgb;
  cv::applyColorMap(one, rgb, cv::COLORMAP_JET);  // JET: blue (slow) → red (fast)
  const auto c = rgb.at<cv::Vec3b>(0, 0);
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
}

Eigen::Vector3d lateral(const std::vector<Eigen::Vector3d>& line, size_t i) {
  const auto& a = line[(i + line.size() - 1) % line.size()];
  const auto& b = line[(i + 1) % line.size()];
  Eigen::Vector3d t = b - a;
  t.z() = 0.0;
  if (t.norm() < 1e-9) return Eigen::Vector3d::UnitY();
  t.normalize();
  return {-t.y(), t.x(), 0.0};
}

}  // namespace

void write_trajectory_png(const std::filesystem::path& path, const PlotTrack& track,
                          const std::vector<PlotSample>& samples, const PlotMarks& marks,
                          const std::string& title) {
  double x_min = 1e9, x_max = -1e9, y_min = 1e9, y_max = -1e9;
  auto extend = [&](const Eigen::Vector3d& p, double pad) {
    x_min = std::min(x_min, p.x() - pad);
    x_max = std::max(x_max, p.x() + pad);
    y_min = std::min(y_min, p.y() - pad);
    y_max = std::max(y_max, p.y() + pad);
  };
  for (const auto& p : track.centerline) extend(p, track.corridor_half_width_m + 1.0);
  for (const auto& s : samples) extend(s.position_m, 1.0);
  if (x_min > x_max) throw std::runtime_error(path.string() + ": nothing to plot");

  const View view{x_min, y_max};
  const int w = 2 * kMarginPx + static_cast<int>(std::ceil((x_max - x_min) * kPixelsPerMetre));
  const int h = 2 * kMarginPx + kLegendPx +
                static_cast<int>(std::ceil((y_max - y_min) * kPixelsPerMetre));
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(250, 250, 250));

  // Corridor: its two edges, and the centerline dashed-looking thin grey.
  const size_t n = track.centerline.size();
  std::vector<cv::Point> left, right, centre;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d off = lateral(track.centerline, i) * track.corridor_half_width_m;
    left.push_back(view.to_px(track.centerline[i] + off));
    right.push_back(view.to_px(track.centerline[i] - off));
    centre.push_back(view.to_px(track.centerline[i]));
  }
  cv::polylines(img, left, true, cv::Scalar(170, 170, 170), 1, cv::LINE_AA);
  cv::polylines(img, right, true, cv::Scalar(170, 170, 170), 1, cv::LINE_AA);
  cv::polylines(img, centre, true, cv::Scalar(215, 215, 215), 1, cv::LINE_AA);

  // Trajectory, coloured by speed; off-track stretches thinner.
  double v_max = 5.0;
  for (const auto& s : samples) v_max = std::max(v_max, s.speed_m_s);
  v_max = 5.0 * std::ceil(v_max / 5.0);
  for (size_t i = 1; i < samples.size(); ++i) {
    const auto& a = samples[i - 1];
    const auto& b = samples[i];
    if ((a.position_m - b.position_m).norm() > 3.0) continue;  // a reset: no connecting line
    cv::line(img, view.to_px(a.position_m), view.to_px(b.position_m),
             speed_colour(b.speed_m_s, v_max), b.on_track ? 2 : 1, cv::LINE_AA);
  }

  // Gates: the opening as a thick dark bar with its number.
  for (const auto& g : track.gates) {
    cv::line(img, view.to_px(g.left), view.to_px(g.right), cv::Scalar(40, 40, 40), 3, cv::LINE_AA);
    const cv::Point label = view.to_px(0.5 * (g.left + g.right)) + cv::Point(6, -6);
    cv::putText(img, std::to_string(g.index), label, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  for (const auto& m : marks.missed_gates) {
    const cv::Point c = view.to_px(m);
    cv::drawMarker(img, c, cv::Scalar(0, 0, 200), cv::MARKER_TILTED_CROSS, 14, 2, cv::LINE_AA);
  }
  for (const auto& m : marks.crashes) {
    cv::circle(img, view.to_px(m), 7, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
  }

  // Title and colour bar.
  cv::putText(img, title, cv::Point(kMarginPx, 24), cv::FONT_HERSHEY_SIMPLEX, 0.55,
              cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
  const int bar_y = h - kLegendPx + 30, bar_x0 = kMarginPx,
            bar_w = std::max(200, w - 2 * kMarginPx - 40);
  for (int i = 0; i < bar_w; ++i) {
    const double v = v_max * i / (bar_w - 1);
    cv::line(img, cv::Point(bar_x0 + i, bar_y), cv::Point(bar_x0 + i, bar_y + 14),
             speed_colour(v, v_max));
  }
  for (int k = 0; k <= 5; ++k) {
    const double v = v_max * k / 5.0;
    const int x = bar_x0 + static_cast<int>(std::lround((bar_w - 1) * k / 5.0));
    char text[32];
    std::snprintf(text, sizeof text, "%.0f", v);
    cv::putText(img, text, cv::Point(x - 8, bar_y + 32), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
  }
  cv::putText(img, "speed (m/s)   x: missed gate   o: crash", cv::Point(bar_x0, bar_y - 8),
              cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(40, 40, 40), 1, cv::LINE_AA);

  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  if (!cv::imwrite(path.string(), img))
    throw std::runtime_error(path.string() + ": cannot write the trajectory plot");
}

}  // namespace cfn::eval
