// The onboard camera: a monocular forward camera, tilted up like a racing FPV camera, rendering
// the scene of host_sim/render/scene.hpp under one of the eight conditions.
//
// Geometry (see docs/camera.md):
//  - Body frame FLU. The optical axis is body +x rotated up (about body -y) by uptilt_deg;
//    image u points to body -y (right), image v points down.
//  - Exact pinhole, no distortion: focal length f = (width / 2) / tan(hfov / 2) pixels,
//    principal point at the image centre ((width - 1) / 2, (height - 1) / 2) in OpenCV's
//    pixel-centre convention (pixel (0, 0) is centred at u = v = 0).
//  - The renderer draws at supersample x the output resolution and averages down with
//    cv::INTER_AREA; that mapping keeps the same pinhole model at the output resolution.
// Units: metres, radians inside, degrees in CameraParams; time in simulated seconds.
#pragma once

#include "host_sim/render/condition.hpp"
#include "host_sim/render/scene.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace cfn::render {

// The single 8-bit channel the networks see (render_gray). Luma is the camera's default (the
// contact sheets, the camera's own tests); red shows the orange gates and poles with about
// twice luma's contrast in six of the eight conditions, and is what the shipped perception
// network sees (docs/training.md, "The input").
enum class NetworkInput : std::uint8_t { Luma, Red };
// "luma" | "red"; throws RenderError naming the text otherwise.
NetworkInput parse_network_input(const std::string& text);
const char* network_input_name(NetworkInput input);
// The input the shipped perception network (firmware/weights) was trained on: the default of
// every race, dataset and evaluation, so that the compiled-in network sees what it learned on.
inline constexpr NetworkInput kShippedPerceptionInput = NetworkInput::Red;

// The up-tilt the shipped perception network's frames were recorded with (every race's,
// dataset's and evaluation's default; another tilt is an experiment's, docs/training.md "A
// camera tilted further up"), and the range CameraParams accepts.
inline constexpr double kShippedCameraUptiltDeg = 25.0;
inline constexpr double kMinUptiltDeg = -60.0, kMaxUptiltDeg = 80.0;
// The supersampling the shipped perception network's frames were drawn with, and the range
// CameraParams accepts. Fewer internal pixels draw a frame faster and anti-alias its edges less
// (docs/camera.md, "Speed"); a network reads the views it was trained on.
inline constexpr int kShippedSupersample = 3;
inline constexpr int kMinSupersample = 1, kMaxSupersample = 8;

struct CameraParams {
  int width = 64;              // output pixels
  int height = 48;             // output pixels
  double hfov_deg = 90.0;      // horizontal field of view, (0, 170]
  double uptilt_deg = kShippedCameraUptiltDeg;  // optical axis above body +x, [kMinUptiltDeg, kMaxUptiltDeg]
  Eigen::Vector3d offset_body_m{0.08, 0.0, 0.03};  // camera centre in the body frame
  int supersample = kShippedSupersample;  // internal resolution factor, [kMinSupersample, kMaxSupersample]
  NetworkInput network_input = NetworkInput::Luma;  // what render_gray returns
};

// Pixel (as Camera::project) of a point given in the body frame (FLU, m), for a camera with
// `params`: where a body-frame waypoint appears in the network's view. nullopt when behind.
// Throws RenderError for invalid params.
std::optional<Eigen::Vector2d> project_body_point(const CameraParams& params, const Eigen::Vector3d& body_point);
// True when `pixel` (from project or project_body_point) lies in the image: inside the outer
// edges of its border pixels, u in [-0.5, width - 0.5] and v in [-0.5, height - 0.5].
bool in_image(const CameraParams& params, const std::optional<Eigen::Vector2d>& pixel);

class Camera {
 public:
  // Throws RenderError naming the field if params or scene are invalid. The ground texture of
  // the condition is generated here from `seed`; rendering is then a pure function of
  // (pose, t_s), so identical inputs give identical bytes.
  Camera(Scene scene, CameraParams params = {}, Condition condition = Condition::grass,
         std::uint64_t seed = 1);
  ~Camera();
  Camera(Camera&&) noexcept;
  Camera& operator=(Camera&&) noexcept;
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  const CameraParams& params() const { return params_; }
  Condition condition() const { return condition_; }
  const Scene& scene() const { return scene_; }
  // Focal length in output pixels.
  double focal_px() const { return focal_px_; }

  // Pixel (u right, v down; output resolution) of a world point seen from a vehicle at
  // `position_m` with `attitude` (body -> world). nullopt if the point is not in front of the
  // camera (depth along the optical axis <= 1 cm). Points outside the image are still returned.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world_point,
                                         const Eigen::Vector3d& position_m,
                                         const Eigen::Quaterniond& attitude) const;

  // Colour view, CV_8UC3 (BGR), params().width x params().height.
  cv::Mat render_color(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& attitude,
                       double t_s) const;
  // The network's view: the colour view as one channel, CV_8UC1, width x height (64 x 48 by
  // default): luma (BT.601), or the red channel with params().network_input = Red.
  cv::Mat render_gray(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& attitude,
                      double t_s) const;

 private:
  struct Impl;
  Scene scene_;
  CameraParams params_;
  Condition condition_;
  std::uint64_t seed_;
  double focal_px_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cfn::render
