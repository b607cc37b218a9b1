#include "host_sim/eval/trajectory_plot.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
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

// The JET colour map (blue slow -> red fast), once, in kSpeedBins bins: the trajectory is drawn
// as one polyline per run of samples in the same bin.
const std::array<cv::Scalar, kSpeedBins>& speed_palette() {
  static const std::array<cv::Scalar, kSpeedBins> palette = [] {
    cv::Mat ramp(1, kSpeedBins, CV_8UC1);
    for (int i = 0; i < kSpeedBins; ++i) ramp.at<uint8_t>(0, i) = static_cast<uint8_t>(std::lround(255.0 * i / (kSpeedBins - 1)));
    cv::Mat rgb;
    cv::applyColorMap(ramp, rgb, cv::COLORMAP_JET);
    std::array<cv::Scalar, kSpeedBins> p;
    for (int i = 0; i < kSpeedBins; ++i) {
      const auto c = rgb.at<cv::Vec3b>(0, i);
      p[static_cast<size_t>(i)] = {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
    }
    return p;
  }();
  return palette;
}

cv::Scalar speed_colour(double speed, double v_max) {
  return speed_palette()[static_cast<size_t>(speed_bin(speed, v_max))];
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

int speed_bin(double speed_m_s, double scale_m_s) {
  const double f = std::clamp(speed_m_s / scale_m_s, 0.0, 1.0);
  return std::min(kSpeedBins - 1, static_cast<int>(f * kSpeedBins));
}

std::array<uint8_t, 3> speed_colour_bgr(double speed_m_s, double scale_m_s) {
  const cv::Scalar c = speed_colour(speed_m_s, scale_m_s);
  return {static_cast<uint8_t>(c[0]), static_cast<uint8_t>(c[1]), static_cast<uint8_t>(c[2])};
}

void write_trajectory_png(const std::filesystem::path& path, const PlotTrack& track,
                          const std::vector<PlotSample>& samples, const PlotMarks& marks,
                          const std::string& title, double speed_scale_m_s) {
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

  // Trajectory, coloured by speed (binned: one polyline per run of samples in the same bin and
  // on-track state); off-track stretches thinner; a reset breaks the line.
  double v_max = speed_scale_m_s;
  if (v_max <= 0) {
    v_max = 5.0;
    for (const auto& s : samples) v_max = std::max(v_max, s.speed_m_s);
    v_max = 5.0 * std::ceil(v_max / 5.0);
  }
  std::vector<cv::Point> run;
  int run_bin = -1;
  bool run_on_track = true;
  auto flush = [&] {
    if (run.size() >= 2) {
      cv::polylines(img, run, false, speed_palette()[static_cast<size_t>(run_bin)], run_on_track ? 2 : 1, cv::LINE_AA);
    }
    run.clear();
  };
  for (size_t i = 1; i < samples.size(); ++i) {
    const auto& a = samples[i - 1];
    const auto& b = samples[i];
    if ((a.position_m - b.position_m).norm() > 3.0) {  // a reset: no connecting line
      flush();
      continue;
    }
    const int bin = speed_bin(b.speed_m_s, v_max);
    if (bin != run_bin || b.on_track != run_on_track) {
      flush();
      run_bin = bin;
      run_on_track = b.on_track;
    }
    if (run.empty()) run.push_back(view.to_px(a.position_m));
    const cv::Point p = view.to_px(b.position_m);
    if (p != run.back()) run.push_back(p);
    else if (run.size() == 1) run.push_back(p);
  }
  flush();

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
