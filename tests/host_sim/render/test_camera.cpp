// The camera's geometry: pinhole projection, uptilt, occlusion, clipping, frame format.
#include "host_sim/render/camera.hpp"
#include "host_sim/render/background.hpp"
#include "host_sim/render/ground_warp.hpp"
#include "host_sim/eval/job_file.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

namespace {

using cfn::render::Camera;
using cfn::render::CameraParams;
using cfn::render::Condition;
using cfn::render::GateGeometry;
using cfn::render::RenderError;
using cfn::render::Scene;

constexpr double kDeg = M_PI / 180.0;

Eigen::Quaterniond yaw_pitch(double yaw_deg, double pitch_down_deg) {
  // Pitch about body +y: positive is nose down (architecture.md conventions).
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch_down_deg * kDeg, Eigen::Vector3d::UnitY()));
}

// A gate facing a vehicle that flies along +x.
GateGeometry gate_at(const Eigen::Vector3d& centre, double size_m, double thickness_m) {
  GateGeometry g;
  g.center = centre;
  g.normal = Eigen::Vector3d::UnitX();
  g.right = -Eigen::Vector3d::UnitY();
  g.up = Eigen::Vector3d::UnitZ();
  g.width_m = g.height_m = size_m;
  g.frame_thickness_m = thickness_m;
  return g;
}

CameraParams precise(int w, int h) {
  CameraParams p;
  p.width = w;
  p.height = h;
  p.supersample = 4;
  p.offset_body_m = Eigen::Vector3d::Zero();
  return p;
}

// The gate's orange under the grass condition (shaded, BGR about (30, 105, 255)), told apart
// from sky, grass, the grey posts, the red boards and markers and their blends by channel ratios.
bool is_gate_orange(const cv::Vec3b& c) {
  return c[2] > 150 && c[1] > 0.3 * c[2] && c[1] < 0.6 * c[2] && c[0] < 0.35 * c[2];
}

struct Blob {
  int count = 0;
  double u_min = 1e9, u_max = -1e9, v_min = 1e9, v_max = -1e9, u_sum = 0, v_sum = 0;
};
Blob gate_pixels(const cv::Mat& bgr, int u_from = 0, int u_to = -1) {
  Blob b;
  if (u_to < 0) u_to = bgr.cols;
  for (int v = 0; v < bgr.rows; ++v) {
    for (int u = u_from; u < u_to; ++u) {
      if (!is_gate_orange(bgr.at<cv::Vec3b>(v, u))) continue;
      ++b.count;
      b.u_min = std::min<double>(b.u_min, u); b.u_max = std::max<double>(b.u_max, u);
      b.v_min = std::min<double>(b.v_min, v); b.v_max = std::max<double>(b.v_max, v);
      b.u_sum += u; b.v_sum += v;
    }
  }
  return b;
}

TEST(RenderCamera, DefaultGrayFrameIs64x48SingleChannel) {
  Scene scene;
  scene.gates.push_back(gate_at({8, 0, 2}, 2.0, 0.2));
  const Camera cam(scene);
  const cv::Mat gray = cam.render_gray({0, 0, 2}, Eigen::Quaterniond::Identity(), 0.0);
  EXPECT_EQ(gray.cols, 64);
  EXPECT_EQ(gray.rows, 48);
  EXPECT_EQ(gray.type(), CV_8UC1);
  EXPECT_TRUE(gray.isContinuous());
  const cv::Mat colour = cam.render_color({0, 0, 2}, Eigen::Quaterniond::Identity(), 0.0);
  EXPECT_EQ(colour.type(), CV_8UC3);
  EXPECT_EQ(colour.cols, 64);
  EXPECT_EQ(colour.rows, 48);
}

TEST(RenderCamera, NetworkInputRedIsTheColourViewsRedChannelAndLumaItsBt601Mix) {
  Scene scene;
  scene.gates.push_back(gate_at({8, 0, 2}, 2.0, 0.2));
  CameraParams p;
  p.network_input = cfn::render::NetworkInput::Red;
  const Camera red_cam(scene, p);
  const Camera luma_cam(scene);
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const cv::Mat colour = red_cam.render_color({0, 0, 2}, q, 0.0);
  const cv::Mat red = red_cam.render_gray({0, 0, 2}, q, 0.0);
  const cv::Mat luma = luma_cam.render_gray({0, 0, 2}, q, 0.0);
  ASSERT_EQ(red.type(), CV_8UC1);
  int differs = 0;
  for (int v = 0; v < red.rows; ++v)
    for (int u = 0; u < red.cols; ++u) {
      const cv::Vec3b bgr = colour.at<cv::Vec3b>(v, u);
      ASSERT_EQ(red.at<uint8_t>(v, u), bgr[2]) << "at " << u << "," << v;
      const double y = 0.299 * bgr[2] + 0.587 * bgr[1] + 0.114 * bgr[0];
      ASSERT_NEAR(luma.at<uint8_t>(v, u), y, 1.0) << "at " << u << "," << v;
      differs += red.at<uint8_t>(v, u) != luma.at<uint8_t>(v, u);
    }
  EXPECT_GT(differs, 100) << "the two inputs are different images";
  EXPECT_EQ(cfn::render::parse_network_input("red"), cfn::render::NetworkInput::Red);
  EXPECT_EQ(cfn::render::parse_network_input("luma"), cfn::render::NetworkInput::Luma);
  EXPECT_THROW(cfn::render::parse_network_input("blue"), RenderError);
}

TEST(RenderCamera, ColourViewHasTheRequestedResolution) {
  CameraParams p;
  p.width = 320;
  p.height = 240;
  const cv::Mat colour = Camera(Scene{}, p).render_color({0, 0, 2}, Eigen::Quaterniond::Identity(), 0.0);
  EXPECT_EQ(colour.cols, 320);
  EXPECT_EQ(colour.rows, 240);
}

TEST(RenderCamera, FocalLengthFollowsTheHorizontalFieldOfView) {
  CameraParams p = precise(64, 48);
  EXPECT_NEAR(Camera(Scene{}, p).focal_px(), 32.0, 1e-12);  // 90 deg: f = half the width
  p.hfov_deg = 60.0;
  EXPECT_NEAR(Camera(Scene{}, p).focal_px(), 32.0 / std::tan(30.0 * kDeg), 1e-12);
}

TEST(RenderCamera, ProjectIsThePinholeWithUptiltAndPrincipalPointAtTheCentre) {
  CameraParams p = precise(64, 48);
  p.uptilt_deg = 25.0;
  const Camera cam(Scene{}, p);
  const Eigen::Vector3d pos(1, 2, 3);
  const auto q = Eigen::Quaterniond::Identity();
  // On the optical axis (25 deg above body +x): the principal point ((W-1)/2, (H-1)/2).
  const auto axis = cam.project(pos + Eigen::Vector3d(std::cos(25 * kDeg), 0, std::sin(25 * kDeg)) * 10, pos, q);
  ASSERT_TRUE(axis.has_value());
  EXPECT_NEAR(axis->x(), 31.5, 1e-9);
  EXPECT_NEAR(axis->y(), 23.5, 1e-9);
  // Straight ahead, level: f * tan(uptilt) below the centre.
  const auto ahead = cam.project(pos + Eigen::Vector3d(10, 0, 0), pos, q);
  ASSERT_TRUE(ahead.has_value());
  EXPECT_NEAR(ahead->x(), 31.5, 1e-9);
  EXPECT_NEAR(ahead->y(), 23.5 + 32.0 * std::tan(25 * kDeg), 1e-9);
  // Body +y is left, so a point to the left on the optical axis plane lands at smaller u.
  const Eigen::Vector3d axis_dir(std::cos(25 * kDeg), 0, std::sin(25 * kDeg));
  const auto left = cam.project(pos + axis_dir * 10 + Eigen::Vector3d(0, 10, 0), pos, q);
  ASSERT_TRUE(left.has_value());
  EXPECT_NEAR(left->x(), 31.5 - 32.0, 1e-9);  // 45 deg left = the image's left edge at hfov 90
  EXPECT_NEAR(left->y(), 23.5, 1e-9);
  // A yawed vehicle: world point rotates with it.
  const auto yq = yaw_pitch(90.0, 0.0);
  const auto yawed = cam.project(pos + Eigen::Vector3d(0, 10, 0), pos, yq);
  ASSERT_TRUE(yawed.has_value());
  EXPECT_NEAR(yawed->x(), ahead->x(), 1e-9);
  EXPECT_NEAR(yawed->y(), ahead->y(), 1e-9);
}

TEST(RenderCamera, CameraOffsetInTheBodyFrameIsApplied) {
  CameraParams p = precise(64, 48);
  p.uptilt_deg = 0.0;
  p.offset_body_m = Eigen::Vector3d(0.1, 0.5, 0.0);  // 0.5 m to the left of the body origin
  const Camera cam(Scene{}, p);
  // A point straight ahead of the camera (not of the body) is on the principal point.
  const auto uv = cam.project(Eigen::Vector3d(10, 0.5, 0), Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  ASSERT_TRUE(uv.has_value());
  EXPECT_NEAR(uv->x(), 31.5, 1e-9);
  EXPECT_NEAR(uv->y(), 23.5, 1e-9);
}

TEST(RenderCamera, ABodyFramePointProjectsAsFromAVehicleAtTheOrigin) {
  CameraParams p = precise(64, 48);
  p.offset_body_m = Eigen::Vector3d(0.08, 0.0, 0.03);
  const Camera cam(Scene{}, p);
  const auto q = yaw_pitch(30.0, 20.0);
  const Eigen::Vector3d pos(4, -2, 6);
  for (const Eigen::Vector3d& b : {Eigen::Vector3d(10, 1, 2), Eigen::Vector3d(3, -2, -1), Eigen::Vector3d(5, 4, 0)}) {
    const auto from_world = cam.project(pos + q * b, pos, q);
    const auto from_body = project_body_point(p, b);
    ASSERT_TRUE(from_world.has_value() && from_body.has_value());
    EXPECT_NEAR(from_body->x(), from_world->x(), 1e-9);
    EXPECT_NEAR(from_body->y(), from_world->y(), 1e-9);
  }
  EXPECT_FALSE(project_body_point(p, Eigen::Vector3d(-5, 0, 0)).has_value());
  CameraParams bad = p;
  bad.hfov_deg = 0.0;
  EXPECT_THROW(project_body_point(bad, Eigen::Vector3d(10, 0, 0)), RenderError);
}

TEST(RenderCamera, InImageMeansInsideTheOuterEdgesOfTheBorderPixels) {
  const CameraParams p = precise(64, 48);
  EXPECT_TRUE(in_image(p, Eigen::Vector2d(31.5, 23.5)));
  EXPECT_TRUE(in_image(p, Eigen::Vector2d(-0.5, -0.5)));
  EXPECT_TRUE(in_image(p, Eigen::Vector2d(63.5, 47.5)));
  EXPECT_FALSE(in_image(p, Eigen::Vector2d(-0.51, 10)));
  EXPECT_FALSE(in_image(p, Eigen::Vector2d(10, 47.51)));
  EXPECT_FALSE(in_image(p, Eigen::Vector2d(63.51, 10)));
  EXPECT_FALSE(in_image(p, Eigen::Vector2d(10, -0.51)));
  EXPECT_FALSE(in_image(p, std::nullopt));
  // With a 25-degree up-tilt the image's lower edge is 36.9 - 25 = 11.9 degrees below the body's
  // x axis: a point 10 m ahead and 8 m below (38.7 degrees) is outside, one 1 m below inside.
  CameraParams tilted = p;
  tilted.uptilt_deg = 25.0;
  EXPECT_FALSE(in_image(tilted, project_body_point(tilted, Eigen::Vector3d(10, 0, -8))));
  EXPECT_TRUE(in_image(tilted, project_body_point(tilted, Eigen::Vector3d(10, 0, -1))));
}

TEST(RenderCamera, PointsBehindOrBesideTheCameraAreNotProjected) {
  const Camera cam(Scene{}, precise(64, 48));
  const Eigen::Vector3d pos(0, 0, 2);
  const auto q = Eigen::Quaterniond::Identity();
  EXPECT_FALSE(cam.project(pos + Eigen::Vector3d(-5, 0, 0), pos, q).has_value());
  EXPECT_FALSE(cam.project(pos + Eigen::Vector3d(-0.5, 3, -1), pos, q).has_value());
  EXPECT_FALSE(cam.project(pos, pos, q).has_value());  // the centre itself
  // Beside the camera, in the plane through its centre normal to the optical axis.
  const Eigen::Vector3d down_axis(std::sin(25 * kDeg), 0, -std::cos(25 * kDeg));
  EXPECT_FALSE(cam.project(pos + down_axis * 3, pos, q).has_value());
  EXPECT_TRUE(cam.project(pos + Eigen::Vector3d(5, 0, 0), pos, q).has_value());
}

// Pixels that change by more than half the gate's contrast when the gate is added.
Blob changed_pixels(const cv::Mat& with, const cv::Mat& without) {
  Blob b;
  for (int v = 0; v < with.rows; ++v) {
    for (int u = 0; u < with.cols; ++u) {
      const cv::Vec3d d = cv::Vec3d(with.at<cv::Vec3b>(v, u)) - cv::Vec3d(without.at<cv::Vec3b>(v, u));
      if (std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2]) < 250) continue;
      ++b.count;
      b.u_min = std::min<double>(b.u_min, u); b.u_max = std::max<double>(b.u_max, u);
      b.v_min = std::min<double>(b.v_min, v); b.v_max = std::max<double>(b.v_max, v);
      b.u_sum += u; b.v_sum += v;
    }
  }
  return b;
}

TEST(RenderCamera, RenderedGateLandsWherePinholeMathSays) {
  // At night the gate is lit against a dark, shadowless background: high contrast, and the
  // pixels that change when the gate is added are exactly the gate's (posts stay dark).
  const CameraParams p = precise(160, 120);
  Scene scene, empty;
  const GateGeometry g = gate_at({8, 0, 2.5}, 2.0, 0.25);
  scene.gates.push_back(g);
  const Camera cam(scene, p, Condition::night);
  // Camera level with the gate centre (so only the front faces show), yawed and pitched so the
  // gate sits off-centre in both axes.
  const Eigen::Vector3d pos(0, 0, 2.5);
  const auto q = yaw_pitch(9.0, 14.0);
  const cv::Mat img = cam.render_color(pos, q, 0.0);
  const Blob blob = changed_pixels(img, Camera(empty, p, Condition::night).render_color(pos, q, 0.0));
  ASSERT_GT(blob.count, 100);
  double u_min = 1e9, u_max = -1e9, v_min = 1e9, v_max = -1e9;
  const double hw = 0.5 * g.width_m + g.frame_thickness_m, hh = 0.5 * g.height_m + g.frame_thickness_m;
  for (int su = -1; su <= 1; su += 2) {
    for (int sv = -1; sv <= 1; sv += 2) {
      const Eigen::Vector3d corner = g.center - g.normal * (0.5 * g.frame_thickness_m) + g.right * (su * hw) + g.up * (sv * hh);
      const auto uv = cam.project(corner, pos, q);
      ASSERT_TRUE(uv.has_value());
      u_min = std::min(u_min, uv->x()); u_max = std::max(u_max, uv->x());
      v_min = std::min(v_min, uv->y()); v_max = std::max(v_max, uv->y());
    }
  }
  // Pixels count as gate when at least about half covered: edges within a pixel.
  EXPECT_NEAR(blob.u_min, u_min, 1.0);
  EXPECT_NEAR(blob.u_max, u_max, 1.0);
  EXPECT_NEAR(blob.v_min, v_min, 1.0);
  EXPECT_NEAR(blob.v_max, v_max, 1.0);
  const auto centre = cam.project(g.center, pos, q);
  ASSERT_TRUE(centre.has_value());
  EXPECT_GT(std::abs(centre->x() - 79.5), 10.0);  // really off-centre
  // The frame's image centroid, by the pinhole: front-face points weighted by their image area
  // (proportional to 1 / depth^3 on a plane).
  const Eigen::Vector3d axis = q * Eigen::Vector3d(std::cos(p.uptilt_deg * kDeg), 0, std::sin(p.uptilt_deg * kDeg));
  double wsum = 0, usum = 0, vsum = 0;
  constexpr int kSamples = 300;
  for (int i = 0; i < kSamples; ++i) {
    for (int j = 0; j < kSamples; ++j) {
      const double a = -hw + 2 * hw * (i + 0.5) / kSamples, b = -hh + 2 * hh * (j + 0.5) / kSamples;
      if (std::abs(a) < 0.5 * g.width_m && std::abs(b) < 0.5 * g.height_m) continue;  // the opening
      const Eigen::Vector3d pt = g.center - g.normal * (0.5 * g.frame_thickness_m) + g.right * a + g.up * b;
      const auto uv = cam.project(pt, pos, q);
      ASSERT_TRUE(uv.has_value());
      const double depth = (pt - pos).dot(axis);
      const double w = 1.0 / (depth * depth * depth);
      wsum += w; usum += w * uv->x(); vsum += w * uv->y();
    }
  }
  // Tolerance: the bars' inner faces (0.25 m deep) show through the opening, about 0.3 px.
  EXPECT_NEAR(blob.u_sum / blob.count, usum / wsum, 0.75);
  EXPECT_NEAR(blob.v_sum / blob.count, vsum / wsum, 0.75);
  // The opening is see-through: the projected gate centre is dark.
  const cv::Vec3b opening = img.at<cv::Vec3b>(static_cast<int>(std::lround(centre->y())), static_cast<int>(std::lround(centre->x())));
  EXPECT_LT(opening[0] + opening[1] + opening[2], 150);
}

// First row (from the top) whose pixel is grass rather than sky, in column u.
int first_ground_row(const cv::Mat& bgr, int u) {
  for (int v = 0; v < bgr.rows; ++v) {
    const cv::Vec3b c = bgr.at<cv::Vec3b>(v, u);
    if (c[1] > c[0] + 15) return v;
  }
  return bgr.rows;
}

TEST(RenderCamera, UptiltMovesTheHorizonByFocalTimesTanUptilt) {
  Scene huge;  // boards and stands so far away they sit on the horizon
  huge.field_x_min = huge.field_y_min = -5000.0;
  huge.field_x_max = huge.field_y_max = 5000.0;
  for (double tilt : {0.0, 12.0, 30.0}) {
    CameraParams p = precise(160, 120);
    p.uptilt_deg = tilt;
    const Camera cam(huge, p);
    const cv::Mat img = cam.render_color({0, 0, 2}, Eigen::Quaterniond::Identity(), 0.0);
    const double expected = 59.5 + cam.focal_px() * std::tan(tilt * kDeg);  // level ray ahead
    for (int u : {5, 80, 150}) {
      // The boundary lies between the last sky row and the first ground row.
      EXPECT_NEAR(first_ground_row(img, u) - 0.5, expected, 1.5) << "uptilt " << tilt << " column " << u;
    }
  }
}

TEST(RenderCamera, RollTiltsTheHorizon) {
  Scene huge;
  huge.field_x_min = huge.field_y_min = -5000.0;
  huge.field_x_max = huge.field_y_max = 5000.0;
  CameraParams p = precise(160, 120);
  p.uptilt_deg = 0.0;
  const Camera cam(huge, p);
  // Roll right (about +x): the right side drops, so on the image the horizon rises on the right.
  const Eigen::Quaterniond roll(Eigen::AngleAxisd(10.0 * kDeg, Eigen::Vector3d::UnitX()));
  const cv::Mat img = cam.render_color({0, 0, 2}, roll, 0.0);
  const double slope = (first_ground_row(img, 150) - first_ground_row(img, 10)) / 140.0;
  EXPECT_NEAR(slope, -std::tan(10.0 * kDeg), 0.03);
}

TEST(RenderCamera, NearGateCoversFarGate) {
  // In fog a gate's colour depends on its distance, so the pixel tells which gate is on top.
  // The far gate is the near one scaled by 3.5 about the camera: identical image footprint.
  CameraParams p = precise(96, 72);
  p.uptilt_deg = 0.0;
  const Eigen::Vector3d pos(0, 0, 2.0);
  const auto q = Eigen::Quaterniond::Identity();
  Scene near_only, far_only, both;
  const GateGeometry near_gate = gate_at({4, 0, 2.0}, 2.0, 0.2);
  const GateGeometry far_gate = gate_at({14, 0, 2.0}, 7.0, 0.7);
  near_only.gates = {near_gate};
  far_only.gates = {far_gate};
  both.gates = {far_gate, near_gate};
  Scene both_reversed;
  both_reversed.gates = {near_gate, far_gate};
  const auto render = [&](const Scene& s) { return Camera(s, p, Condition::fog).render_color(pos, q, 0.0); };
  const cv::Mat a = render(near_only), b = render(far_only), ab = render(both), ba = render(both_reversed);
  // Middle of the top bar.
  const auto uv = Camera(both, p).project(near_gate.center + near_gate.up * 1.1, pos, q);
  ASSERT_TRUE(uv.has_value());
  const cv::Point px(static_cast<int>(std::lround(uv->x())), static_cast<int>(std::lround(uv->y())));
  const cv::Vec3b near_colour = a.at<cv::Vec3b>(px), far_colour = b.at<cv::Vec3b>(px);
  ASSERT_GT(cv::norm(cv::Vec3d(near_colour) - cv::Vec3d(far_colour)), 30.0) << "fog must tell the gates apart";
  for (const cv::Mat* m : {&ab, &ba}) {
    EXPECT_LE(cv::norm(cv::Vec3d(m->at<cv::Vec3b>(px)) - cv::Vec3d(near_colour)), 2.0);
  }
}

TEST(RenderCamera, MarkerInFrontOfAGateHidesItAndBehindItIsHidden) {
  CameraParams p = precise(96, 72);
  p.uptilt_deg = 0.0;
  const Eigen::Vector3d pos(0, 0, 0.5);
  const auto q = Eigen::Quaterniond::Identity();
  // A low gate whose bottom bar is at 0.4..0.6 m, the marker pole (0..1.5 m) in line with its middle.
  const GateGeometry g = gate_at({10, 0, 1.6}, 2.0, 0.2);
  Scene in_front, behind;
  in_front.gates = behind.gates = {g};
  in_front.left_markers = {Eigen::Vector3d(5, 0, 0)};
  behind.left_markers = {Eigen::Vector3d(20, 0, 0)};
  const Camera cam(in_front, p);
  const auto uv = cam.project(g.center - g.up * 1.1, pos, q);  // bottom bar centre
  ASSERT_TRUE(uv.has_value());
  const cv::Point px(static_cast<int>(std::lround(uv->x())), static_cast<int>(std::lround(uv->y())));
  EXPECT_FALSE(is_gate_orange(cam.render_color(pos, q, 0.0).at<cv::Vec3b>(px)));
  EXPECT_TRUE(is_gate_orange(Camera(behind, p).render_color(pos, q, 0.0).at<cv::Vec3b>(px)));
}

TEST(RenderCamera, PolygonsCrossingTheCameraPlaneAreClippedNotMirrored) {
  // A 40 m wide gate standing along the flight direction, 3 m to the left: its bars run from
  // behind the camera to far ahead. Only the left half of the image may show it.
  GateGeometry g;
  g.center = {0, 3, 2.5};
  g.normal = Eigen::Vector3d::UnitY();
  g.right = Eigen::Vector3d::UnitX();
  g.up = Eigen::Vector3d::UnitZ();
  g.width_m = 40.0;
  g.height_m = 2.0;
  g.frame_thickness_m = 0.3;
  Scene scene;
  scene.gates = {g};
  CameraParams p = precise(96, 72);
  p.uptilt_deg = 0.0;
  const cv::Mat img = Camera(scene, p).render_color({0, 0, 2.5}, Eigen::Quaterniond::Identity(), 0.0);
  EXPECT_GT(gate_pixels(img, 0, 40).count, 50);
  EXPECT_EQ(gate_pixels(img, 50, 96).count, 0);
}

TEST(RenderCamera, InvalidParametersNameTheField) {
  const auto message = [](const CameraParams& p, const Scene& s) -> std::string {
    try {
      Camera cam(s, p);
    } catch (const RenderError& e) {
      return e.what();
    }
    return "";
  };
  CameraParams bad;
  bad.width = 0;
  EXPECT_NE(message(bad, Scene{}).find("CameraParams.width"), std::string::npos);
  bad = CameraParams{};
  bad.hfov_deg = 180.0;
  EXPECT_NE(message(bad, Scene{}).find("CameraParams.hfov_deg"), std::string::npos);
  bad = CameraParams{};
  bad.supersample = 0;
  EXPECT_NE(message(bad, Scene{}).find("CameraParams.supersample"), std::string::npos);
  Scene s;
  s.gates.push_back(gate_at({5, 0, 2}, 2.0, 0.2));
  s.gates.push_back(gate_at({9, 0, 2}, -1.0, 0.2));
  EXPECT_NE(message(CameraParams{}, s).find("Scene.gates[1].width_m"), std::string::npos);
  s.gates.pop_back();
  s.gates[0].normal = Eigen::Vector3d(0, 0, 0);
  EXPECT_NE(message(CameraParams{}, s).find("Scene.gates[0].normal"), std::string::npos);
  Scene field;
  field.field_x_min = 10.0;
  field.field_x_max = -10.0;
  EXPECT_NE(message(CameraParams{}, field).find("Scene.field_x_min"), std::string::npos);
  EXPECT_THROW(Camera{field}, std::runtime_error);  // RenderError is a runtime_error
}

TEST(RenderCamera, FieldGrowsToHoldTheCourseWithAMargin) {
  Scene s;  // default field -60..60 x -40..40
  s.gates.push_back(gate_at({100, 0, 2}, 2.0, 0.2));
  s.left_markers.push_back({0, -70, 0});
  cfn::render::fit_field_to_content(s, 15.0);
  EXPECT_NEAR(s.field_x_max, 100 + 15 + 1.0 + 0.2, 1e-12);  // margin + half the frame's size
  EXPECT_NEAR(s.field_y_min, -85.0, 1e-12);
  EXPECT_EQ(s.field_x_min, -60.0);  // never shrinks
  EXPECT_EQ(s.field_y_max, 40.0);
}

// The shipped perception networks were trained on these exact pixels, so a change to the
// renderer that moves any of them (a cheaper anti-aliasing, another rounding, an OpenCV call
// swapped) invalidates every trained network and every perception figure in docs/results.md.
// This pins a hash of the colour frames of 12 poses in each condition at the production camera
// parameters. If it fails on purpose: retrain (make train), re-measure docs/results.md's
// perception sections, then update the hashes here. Pinned on an AMD EPYC; the perception
// flights measured on an Intel Xeon reproduce on it, so the pixels agree across the two.
TEST(RenderCamera, PixelsArePinnedForTheShippedPerceptionNetworks) {
  constexpr std::array<std::uint64_t, 8> kPinned = {
      0x15ce1b894e2b1c65ull, 0x9d5f423e8f337d85ull, 0x186a18b48846e321ull, 0x7a5a2215f0ee5a2eull,
      0x7d60bfedd7963a49ull, 0x81d2b25c9db59d49ull, 0x1a988e7553c04ff8ull, 0x4ce286ae41550707ull};
  const auto pose = cfn::render::demo_pose();
  for (std::size_t c = 0; c < cfn::render::kAllConditions.size(); ++c) {
    const Condition condition = cfn::render::kAllConditions[c];
    const Camera cam(cfn::render::demo_scene(), CameraParams{}, condition, 1);
    std::uint64_t hash = 14695981039346656037ull;  // FNV-1a's offset basis (cfn::eval::fnv1a's default)
    for (int k = 0; k < 12; ++k) {
      // Along the corridor, climbing and pitching, so sky, clouds, sun, ground and gates all
      // appear; t moves the rain's streaks.
      const Eigen::Vector3d p = pose.position_m + Eigen::Vector3d(1.5 * k, 0.2 * k, 0.25 * (k % 5));
      const Eigen::Quaterniond q = pose.attitude * yaw_pitch(6.0 * (k % 4) - 9.0, 12.0 - 4.0 * k);
      const cv::Mat frame = cam.render_color(p, q, k / 60.0);
      ASSERT_TRUE(frame.isContinuous());
      hash = cfn::eval::fnv1a(
          std::string_view(reinterpret_cast<const char*>(frame.data), frame.total() * frame.elemSize()), hash);
    }
    EXPECT_EQ(hash, kPinned[c]) << "camera pixels changed in " << cfn::render::condition_name(condition)
                                << " (hash 0x" << std::hex << hash << std::dec
                                << "): see the comment above this test";
  }
}

// Cameras built one after another keep the last two ground textures of their thread (camera.cpp,
// ground_texture). A camera whose texture came from that store draws the frames of one that
// built its own in a fresh thread, across keys that evict each other: two seeds, two fields and
// two conditions in turn.
TEST(RenderCamera, ACameraDrawsTheSameFramesWithAKeptGroundTexture) {
  const auto pose = cfn::render::demo_pose();
  cfn::render::Scene wide = cfn::render::demo_scene();
  wide.field_x_max += 7.0;
  struct Key {
    const cfn::render::Scene* scene;
    Condition condition;
    std::uint64_t seed;
  };
  const cfn::render::Scene demo = cfn::render::demo_scene();
  const std::array<Key, 7> keys = {Key{&demo, Condition::grass, 1}, Key{&demo, Condition::grass, 2},
                                   Key{&demo, Condition::grass, 1}, Key{&wide, Condition::grass, 1},
                                   Key{&demo, Condition::snow, 1},  Key{&demo, Condition::grass, 1},
                                   Key{&wide, Condition::grass, 1}};
  const auto frame = [&](const Key& key) {
    const Camera cam(*key.scene, CameraParams{}, key.condition, key.seed);
    return cam.render_color(pose.position_m, pose.attitude, 0.0);
  };
  std::vector<cv::Mat> kept;
  for (const Key& key : keys) kept.push_back(frame(key));
  for (std::size_t i = 0; i < keys.size(); ++i) {
    cv::Mat fresh;
    std::thread([&] { fresh = frame(keys[i]); }).join();  // a new thread keeps no texture
    EXPECT_EQ(cv::norm(kept[i], fresh, cv::NORM_INF), 0.0) << "camera " << i;
  }
  // The keys draw different grounds, so a texture of the wrong key would have shown.
  EXPECT_GT(cv::norm(kept[0], kept[1], cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(kept[0], kept[3], cv::NORM_INF), 0.0);
}

// Frames rendered with `use_scalar(true)` and `use_scalar(false)` that differ, and the frames
// rendered, over every condition, three sizes and supersamplings (rows whose width is not a
// multiple of 4 or 8) and 16 poses each: yaw round the field, pitch from the sky (sun, clouds)
// down to the ground, `pitch_top_deg` - `pitch_step_deg` * k, the last one under the ground.
std::pair<int, int> frames_differing(const std::function<void(bool)>& use_scalar, double pitch_top_deg,
                                     double pitch_step_deg) {
  const auto pose = cfn::render::demo_pose();
  struct Case {
    int width, height, supersample;
  };
  int frames = 0, differing = 0;
  for (const Case& size : {Case{64, 48, 3}, Case{61, 47, 1}, Case{33, 25, 2}}) {
    CameraParams params;
    params.width = size.width;
    params.height = size.height;
    params.supersample = size.supersample;
    for (const Condition condition : cfn::render::kAllConditions) {
      const Camera cam(cfn::render::demo_scene(), params, condition, 3);
      for (int k = 0; k < 16; ++k) {
        Eigen::Vector3d p = pose.position_m + Eigen::Vector3d(2.0 * k - 12.0, 0.7 * k - 5.0, 0.4 * (k % 6));
        if (k == 15) p.z() = -0.5;  // under the ground plane: only ground to see
        const Eigen::Quaterniond q = pose.attitude * yaw_pitch(23.0 * k, pitch_top_deg - pitch_step_deg * k);
        use_scalar(true);
        const cv::Mat scalar = cam.render_color(p, q, k / 60.0);
        use_scalar(false);
        const cv::Mat vector = cam.render_color(p, q, k / 60.0);
        ++frames;
        differing += cv::norm(scalar, vector, cv::NORM_INF) > 0 ? 1 : 0;
      }
    }
  }
  return {differing, frames};
}

// The background pass has two builds, the scalar loop and four pixels at a time with AVX2
// (host_sim/render/background.hpp); the pinned hashes above hold only for the build the machine
// takes. Both must give the same bytes in every condition: sky, clouds, sun, field, the ground
// outside it, a camera below the ground plane, and rows whose width is not a multiple of 4.
TEST(RenderCamera, TheAvx2BackgroundGivesTheScalarLoopsBytes) {
  cfn::render::detail::force_scalar_background(false);
  if (!cfn::render::detail::background_uses_avx2()) GTEST_SKIP() << "this CPU has no AVX2: only the scalar loop runs";
  const auto [differing, frames] = frames_differing(cfn::render::detail::force_scalar_background, 75.0, 11.0);
  EXPECT_EQ(differing, 0) << "of " << frames << " frames";
}

// The camera's ground with AVX2 (GroundWarp and its blend, a row at a time) and without it
// (cv::warpPerspective into an image, the scalar blend): the same frames, with poses from a
// long look across the field to a camera under the ground.
TEST(RenderCamera, TheVectorGroundWarpGivesWarpPerspectivesFrames) {
  cfn::render::detail::force_scalar_ground_warp(false);
  if (!cfn::render::detail::ground_warp_uses_avx2()) GTEST_SKIP() << "this CPU has no AVX2: only cv::warpPerspective runs";
  const auto [differing, frames] = frames_differing(cfn::render::detail::force_scalar_ground_warp, 40.0, 7.0);
  EXPECT_EQ(differing, 0) << "of " << frames << " frames";
}

}  // namespace
