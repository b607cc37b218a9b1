#include "host_sim/render/camera.hpp"

#include "host_sim/render/background.hpp"
#include "host_sim/render/downsample.hpp"
#include "host_sim/render/environment.hpp"
#include "host_sim/render/ground_warp.hpp"
#include "host_sim/render/polygon_fill.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <optional>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

namespace cfn::render {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kNearPlane_m = 0.01;   // project(): points closer than this are "behind"
constexpr double kClipNear_m = 0.05;    // polygons are clipped at this depth
constexpr double kBoardHeight_m = 1.2;  // advertising boards around the field
constexpr double kStandDepth_m = 25.0;  // stands rise behind the boards ...
constexpr double kStandTop_m = 14.0;    // ... up to this height
constexpr double kMarkerWidth_m = 0.25;
constexpr double kMarkerHeight_m = 1.5;
constexpr double kMarkerTipFrom_m = 1.0;  // upper band of a marker pole
constexpr double kCloudHeight_m = 400.0;
constexpr int kPolySubpixelBits = 4;      // fillConvexPoly vertex precision 1/16 px
// A gate, post or marker whose bounding sphere lies this far (internal pixels) outside the
// image, or wholly behind the clipping plane, is not drawn: none of its polygons could touch a
// pixel, so skipping it leaves every pixel as it was (docs/performance.md, "The camera").
constexpr double kCullMargin_px = 4.0;
constexpr double kCullSlack_m = 1e-6;     // far above the rounding of the polygons' corners

// splitmix64: a small, fully specified generator so rain and stars are identical everywhere.
std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double uniform01(std::uint64_t& s) { return static_cast<double>(splitmix(s) >> 11) * 0x1.0p-53; }

std::string num(double v) { return std::to_string(v); }

void require(bool ok, const std::string& what) {
  if (!ok) throw RenderError(what);
}

void validate(const CameraParams& p) {
  require(p.width >= 1 && p.width <= 4096, "CameraParams.width must be in [1, 4096] (got " + std::to_string(p.width) + ")");
  require(p.height >= 1 && p.height <= 4096, "CameraParams.height must be in [1, 4096] (got " + std::to_string(p.height) + ")");
  require(p.hfov_deg > 0.0 && p.hfov_deg <= 170.0, "CameraParams.hfov_deg must be in (0, 170] (got " + num(p.hfov_deg) + ")");
  require(p.uptilt_deg >= kMinUptiltDeg && p.uptilt_deg <= kMaxUptiltDeg,
          "CameraParams.uptilt_deg must be in [-60, 80] (got " + num(p.uptilt_deg) + ")");
  static_assert(kMinUptiltDeg == -60.0 && kMaxUptiltDeg == 80.0, "the message above names the range");
  require(p.supersample >= kMinSupersample && p.supersample <= kMaxSupersample,
          "CameraParams.supersample must be in [1, 8] (got " + std::to_string(p.supersample) + ")");
  static_assert(kMinSupersample == 1 && kMaxSupersample == 8, "the message above names the range");
  require(p.offset_body_m.allFinite(), "CameraParams.offset_body_m must be finite");
}

void validate_unit(const Eigen::Vector3d& v, const std::string& field) {
  require(v.allFinite() && std::abs(v.norm() - 1.0) < 1e-3, "Scene." + field + " must be a unit vector");
}

void validate(const Scene& s) {
  require(std::isfinite(s.field_x_min) && std::isfinite(s.field_x_max) && s.field_x_min < s.field_x_max,
          "Scene.field_x_min must be < Scene.field_x_max (got " + num(s.field_x_min) + ", " + num(s.field_x_max) + ")");
  require(std::isfinite(s.field_y_min) && std::isfinite(s.field_y_max) && s.field_y_min < s.field_y_max,
          "Scene.field_y_min must be < Scene.field_y_max (got " + num(s.field_y_min) + ", " + num(s.field_y_max) + ")");
  for (std::size_t i = 0; i < s.gates.size(); ++i) {
    const GateGeometry& g = s.gates[i];
    const std::string at = "gates[" + std::to_string(i) + "]";
    require(g.center.allFinite(), "Scene." + at + ".center must be finite");
    validate_unit(g.normal, at + ".normal");
    validate_unit(g.right, at + ".right");
    validate_unit(g.up, at + ".up");
    require(g.width_m > 0.0, "Scene." + at + ".width_m must be > 0 (got " + num(g.width_m) + ")");
    require(g.height_m > 0.0, "Scene." + at + ".height_m must be > 0 (got " + num(g.height_m) + ")");
    require(g.frame_thickness_m > 0.0, "Scene." + at + ".frame_thickness_m must be > 0 (got " + num(g.frame_thickness_m) + ")");
  }
  for (std::size_t i = 0; i < s.left_markers.size(); ++i)
    require(s.left_markers[i].allFinite(), "Scene.left_markers[" + std::to_string(i) + "] must be finite");
  for (std::size_t i = 0; i < s.right_markers.size(); ++i)
    require(s.right_markers[i].allFinite(), "Scene.right_markers[" + std::to_string(i) + "] must be finite");
}

// f = (width / 2) / tan(hfov / 2), in output pixels.
double focal_px_of(const CameraParams& params) {
  return 0.5 * params.width / std::tan(0.5 * params.hfov_deg * kDegToRad);
}

// Camera axes in the body frame (columns: image right, image down, optical axis).
Eigen::Matrix3d body_from_camera(double uptilt_rad) {
  const double c = std::cos(uptilt_rad), s = std::sin(uptilt_rad);
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(s, 0, -c);
  r.col(2) = Eigen::Vector3d(c, 0, s);
  return r;
}

using detail::lerp;

// One convex polygon after clipping, in camera coordinates.
struct Polygon {
  static constexpr int kMaxVertices = 12;  // 4 corners + one per clipping plane, with margin
  std::array<Eigen::Vector3d, kMaxVertices> v;
  int n = 0;
  cv::Vec3d colour;
  double depth = 0.0;  // distance of the centroid from the camera (painter's key)
};

// The view of one frame at the internal resolution.
struct View {
  Eigen::Matrix3d cam_from_world;
  Eigen::Vector3d centre;  // camera centre, world
  double f, cx, cy;
  int w, h;
  double guard;            // |x| <= guard * z keeps projected coordinates bounded
  double slope_x, slope_y; // |x| / z, |y| / z of the image's edges widened by kCullMargin_px

  Eigen::Vector3d to_camera(const Eigen::Vector3d& p) const { return cam_from_world * (p - centre); }
  // True when no point within `radius` of `world_centre` is both in front of the clipping
  // plane and inside the (widened) image: what such a sphere holds cannot reach a pixel.
  bool sphere_unseen(const Eigen::Vector3d& world_centre, double radius) const {
    const Eigen::Vector3d pc = to_camera(world_centre);
    const double r = radius + kCullSlack_m;
    if (pc.z() < kClipNear_m - r) return true;
    // Signed distance beyond each side plane through the camera centre, x = +-slope_x * z ...
    const double beyond_x = (std::abs(pc.x()) - slope_x * pc.z()) / std::sqrt(1.0 + slope_x * slope_x);
    const double beyond_y = (std::abs(pc.y()) - slope_y * pc.z()) / std::sqrt(1.0 + slope_y * slope_y);
    return beyond_x > r || beyond_y > r;
  }
  cv::Point to_pixel_fixed(const Eigen::Vector3d& pc) const {
    constexpr double scale = 1 << kPolySubpixelBits;
    return {static_cast<int>(detail::round_half_away((cx + f * pc.x() / pc.z()) * scale)),
            static_cast<int>(detail::round_half_away((cy + f * pc.y() / pc.z()) * scale))};
  }
};

// Sutherland-Hodgman against the near plane and a guard band around the frustum. Returns the
// number of vertices left (0 when the polygon is entirely outside).
int clip(const Eigen::Vector3d* in, int n, const View& view, Polygon& out) {
  const double g = view.guard;
  const auto plane = [&](int k, const Eigen::Vector3d& p) {
    switch (k) {
      case 0: return p.z() - kClipNear_m;
      case 1: return g * p.z() - p.x();
      case 2: return g * p.z() + p.x();
      case 3: return g * p.z() - p.y();
      default: return g * p.z() + p.y();
    }
  };
  int na = std::min(n, Polygon::kMaxVertices);
  // Most polygons lie inside every plane, and then each pass keeps the vertices as they are.
  bool inside = true;
  for (int i = 0; i < na && inside; ++i) {
    for (int k = 0; k < 5; ++k) inside = inside && plane(k, in[i]) >= 0;
  }
  if (inside) {
    out.n = na < 3 ? 0 : na;
    for (int i = 0; i < out.n; ++i) out.v[i] = in[i];
    return out.n;
  }
  std::array<Eigen::Vector3d, Polygon::kMaxVertices> buffers[2];
  for (int i = 0; i < na; ++i) buffers[0][i] = in[i];
  int from = 0;  // the buffer holding the polygon so far; each pass writes the other
  for (int k = 0; k < 5 && na > 0; ++k) {
    const auto& a = buffers[from];
    auto& b = buffers[1 - from];
    int nb = 0;
    for (int i = 0; i < na; ++i) {
      const Eigen::Vector3d& p = a[i];
      const Eigen::Vector3d& q = a[(i + 1) % na];
      const double dp = plane(k, p), dq = plane(k, q);
      if (dp >= 0 && nb < Polygon::kMaxVertices) b[nb++] = p;
      if ((dp >= 0) != (dq >= 0) && nb < Polygon::kMaxVertices) b[nb++] = p + (q - p) * (dp / (dp - dq));
    }
    from = 1 - from;
    na = nb;
  }
  out.n = na < 3 ? 0 : na;
  for (int i = 0; i < out.n; ++i) out.v[i] = buffers[from][i];
  return out.n;
}

// The working images of render_color, per thread and kept from frame to frame. Fresh images
// each frame (about 300 KB at 3x supersampling) cost page faults, and cv::Mat::zeros fills
// through cv::Mat::operator=(Scalar): together about a sixth of a frame (perf, 2026-12-18).
// Only the returned image is allocated per frame.
struct Scratch {
  cv::Mat img, covered, ground_mask, ground_fog, warped, shadow, streaks;
  std::vector<std::uint8_t> warped_row;  // one ROI row of the warped texture (GroundWarp::row)
};

Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

cv::Mat& zeroed(cv::Mat& m, int rows, int cols, int type) {
  m.create(rows, cols, type);  // a no-op when the size and type are unchanged
  std::memset(m.data, 0, m.total() * m.elemSize());  // create() makes a continuous image
  return m;
}

struct Box {
  Eigen::Vector3d centre;
  std::array<Eigen::Vector3d, 3> axis;  // orthonormal
  std::array<double, 3> half;           // half extents along axis
  double radius() const { return std::sqrt(half[0] * half[0] + half[1] * half[1] + half[2] * half[2]); }
};

// The visible faces (facing the camera) of a box; `emit(corners, outward_normal)`.
template <class Emit>
void box_faces(const Box& b, const Eigen::Vector3d& eye, bool cull, Emit&& emit) {
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      const Eigen::Vector3d n = sgn * b.axis[k];
      const Eigen::Vector3d fc = b.centre + n * b.half[k];
      if (cull && n.dot(eye - fc) <= 0) continue;
      const Eigen::Vector3d di = b.axis[i] * b.half[i], dj = b.axis[j] * b.half[j];
      const std::array<Eigen::Vector3d, 4> q = {fc - di - dj, fc + di - dj, fc + di + dj, fc - di + dj};
      emit(q.data(), n);
    }
  }
}

// The four bars of a gate's frame plus two posts down to the ground.
void gate_boxes(const GateGeometry& g, std::vector<Box>& bars, std::vector<Box>& posts) {
  const double t = g.frame_thickness_m, hw = 0.5 * g.width_m, hh = 0.5 * g.height_m;
  const std::array<Eigen::Vector3d, 3> ax = {g.right, g.up, g.normal};
  bars.push_back({g.center + g.up * (hh + 0.5 * t), ax, {hw + t, 0.5 * t, 0.5 * t}});
  bars.push_back({g.center - g.up * (hh + 0.5 * t), ax, {hw + t, 0.5 * t, 0.5 * t}});
  bars.push_back({g.center + g.right * (hw + 0.5 * t), ax, {0.5 * t, hh, 0.5 * t}});
  bars.push_back({g.center - g.right * (hw + 0.5 * t), ax, {0.5 * t, hh, 0.5 * t}});
  for (int s = -1; s <= 1; s += 2) {
    const Eigen::Vector3d foot_top = g.center + g.right * (s * (hw + 0.5 * t)) - g.up * (hh + t);
    if (foot_top.z() <= 0.05) continue;
    Eigen::Vector3d fwd = g.normal;
    fwd.z() = 0;
    if (fwd.norm() < 1e-6) continue;  // a gate lying flat has no posts
    fwd.normalize();
    const Eigen::Vector3d side = Eigen::Vector3d::UnitZ().cross(fwd);
    const double w = 0.3 * t;
    posts.push_back({Eigen::Vector3d(foot_top.x(), foot_top.y(), 0.5 * foot_top.z()),
                     {side, fwd, Eigen::Vector3d::UnitZ()}, {w, w, 0.5 * foot_top.z()}});
  }
}

// The ground texture of a condition, field and seed, kept per thread for the last two such
// keys. Races flown one after another on one track and condition (eval's pilots, a dataset's
// pilots, learn's episodes, a benchmark's repetitions) then share one texture instead of each
// camera building it (11-65 ms for grass on test-01-oval, 46-200 ms for grass-hd). The texture
// is a function of the key alone (make_ground_texture reads nothing else of the scene;
// RenderConditions.AGroundTextureDoesNotDependOnTheTexturesBuiltBeforeIt), cameras only
// read it, and cv::Mat shares its bytes with a thread-safe count: the frames are the same.
detail::GroundTexture ground_texture(Condition condition, const Scene& scene, std::uint64_t seed) {
  struct Entry {
    Condition condition;
    double x_min, x_max, y_min, y_max;
    std::uint64_t seed;
    detail::GroundTexture texture;
    bool matches(Condition c, const Scene& s, std::uint64_t sd) const {
      return condition == c && x_min == s.field_x_min && x_max == s.field_x_max && y_min == s.field_y_min &&
             y_max == s.field_y_max && seed == sd;
    }
  };
  thread_local std::array<std::optional<Entry>, 2> kept;  // [0]: the latest
  for (std::size_t i = 0; i < kept.size(); ++i) {
    if (kept[i] && kept[i]->matches(condition, scene, seed)) {
      if (i != 0) std::swap(kept[0], kept[i]);
      return kept[0]->texture;
    }
  }
  kept[1] = std::move(kept[0]);
  kept[0] = Entry{condition, scene.field_x_min, scene.field_x_max, scene.field_y_min, scene.field_y_max, seed,
                  detail::make_ground_texture(condition, scene, seed)};
  return kept[0]->texture;
}

}  // namespace

struct Camera::Impl {
  detail::Environment env;
  std::vector<Box> bars, posts;           // the gates' frames and posts, built once
  detail::GroundTexture ground;
  cv::Mat clouds;                         // CV_32F cloud cover in [0, 1], tiles across the sky
  double cloud_texel_m = 4.0;
  std::vector<Eigen::Vector3d> stars;     // unit directions
  std::array<float, 1025> fog_lut{};      // 1 - exp(-x), x = distance / visibility in [0, 8]
};

Camera::Camera(Scene scene, CameraParams params, Condition condition, std::uint64_t seed)
    : scene_(std::move(scene)), params_(params), condition_(condition), seed_(seed) {
  validate(params_);
  validate(scene_);
  condition_name(condition_);  // throws for a value outside the enum
  for (auto& g : scene_.gates) {
    g.normal.normalize();
    g.right.normalize();
    g.up.normalize();
  }
  focal_px_ = focal_px_of(params_);
  impl_ = std::make_unique<Impl>();
  impl_->env = detail::environment_of(condition_);
  for (const auto& g : scene_.gates) gate_boxes(g, impl_->bars, impl_->posts);
  impl_->ground = ground_texture(condition_, scene_, seed_);
  for (std::size_t i = 0; i < impl_->fog_lut.size(); ++i)
    impl_->fog_lut[i] = static_cast<float>(1.0 - std::exp(-static_cast<double>(i) / 128.0));
  if (impl_->env.clouds) {
    cv::RNG rng(seed_ * 31 + 7);
    cv::Mat sum = cv::Mat::zeros(256, 256, CV_32F);
    double amp = 1.0;
    for (int cell = 32; cell >= 4; cell /= 2, amp *= 0.5) {
      cv::Mat grid(256 / cell, 256 / cell, CV_32F);
      rng.fill(grid, cv::RNG::UNIFORM, -1.0, 1.0);
      // Periodic upsampling keeps the cloud layer tileable.
      cv::Mat big;
      cv::Mat padded;
      cv::copyMakeBorder(grid, padded, 2, 2, 2, 2, cv::BORDER_WRAP);
      cv::resize(padded, big, cv::Size((padded.cols) * cell, (padded.rows) * cell), 0, 0, cv::INTER_CUBIC);
      sum += amp * big(cv::Rect(2 * cell, 2 * cell, 256, 256));
    }
    cv::Mat cover = (sum + 0.05) * 1.4;  // soft-edged cumulus, about half the sky
    cv::threshold(cover, cover, 1.0, 1.0, cv::THRESH_TRUNC);
    cv::max(cover, 0.0, impl_->clouds);
  }
  if (impl_->env.stars) {
    std::uint64_t s = seed_ ^ 0x5EED57A25ull;
    for (int i = 0; i < 400; ++i) {
      const double z = 0.05 + 0.95 * uniform01(s), az = 2 * M_PI * uniform01(s);
      const double r = std::sqrt(1 - z * z);
      impl_->stars.emplace_back(r * std::cos(az), r * std::sin(az), z);
    }
  }
}

Camera::~Camera() = default;
Camera::Camera(Camera&&) noexcept = default;
Camera& Camera::operator=(Camera&&) noexcept = default;

namespace {

// The pinhole projection of docs/camera.md, shared by Camera::project and project_body_point.
std::optional<Eigen::Vector2d> project_pinhole(const CameraParams& params, double focal_px,
                                               const Eigen::Vector3d& world_point, const Eigen::Vector3d& position_m,
                                               const Eigen::Matrix3d& world_from_body) {
  const Eigen::Matrix3d world_from_cam = world_from_body * body_from_camera(params.uptilt_deg * kDegToRad);
  const Eigen::Vector3d centre = position_m + world_from_body * params.offset_body_m;
  const Eigen::Vector3d pc = world_from_cam.transpose() * (world_point - centre);
  if (!(pc.z() > kNearPlane_m)) return std::nullopt;
  const double cx = 0.5 * (params.width - 1), cy = 0.5 * (params.height - 1);
  return Eigen::Vector2d(cx + focal_px * pc.x() / pc.z(), cy + focal_px * pc.y() / pc.z());
}

}  // namespace

std::optional<Eigen::Vector2d> Camera::project(const Eigen::Vector3d& world_point,
                                               const Eigen::Vector3d& position_m,
                                               const Eigen::Quaterniond& attitude) const {
  return project_pinhole(params_, focal_px_, world_point, position_m, attitude.normalized().toRotationMatrix());
}

std::optional<Eigen::Vector2d> project_body_point(const CameraParams& params, const Eigen::Vector3d& body_point) {
  validate(params);
  return project_pinhole(params, focal_px_of(params), body_point, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity());
}

bool in_image(const CameraParams& params, const std::optional<Eigen::Vector2d>& pixel) {
  return pixel && pixel->x() >= -0.5 && pixel->x() <= params.width - 0.5 && pixel->y() >= -0.5 &&
         pixel->y() <= params.height - 0.5;
}

namespace {

// Everything one frame needs while it is drawn.
struct Painter {
  const View& view;
  const detail::Environment& env;
  std::vector<Polygon> polys;
  std::vector<std::uint32_t> order;  // draw()'s order of `polys`

  // Face colour under the condition's light, then fog by distance. `normal` may be zero for
  // billboards (lit as if facing the sun's horizontal direction, half strength).
  cv::Vec3d lit(const cv::Vec3d& base, const Eigen::Vector3d& normal, bool emissive) const {
    if (emissive && env.lit_gates) return base;
    const double ndotl = normal.isZero() ? 0.5 * std::max(0.0, std::sqrt(1 - env.sun_dir.z() * env.sun_dir.z()))
                                         : std::max(0.0, normal.dot(env.sun_dir));
    const double shade = env.ambient + env.diffuse * ndotl;
    return {base[0] * env.sun_colour[0] / 255.0 * shade, base[1] * env.sun_colour[1] / 255.0 * shade,
            base[2] * env.sun_colour[2] / 255.0 * shade};
  }

  void add(const Eigen::Vector3d* world, int n, const cv::Vec3d& colour, double fog_scale,
           const float* lut, double visibility_m) {
    std::array<Eigen::Vector3d, Polygon::kMaxVertices> cam;
    for (int i = 0; i < n; ++i) cam[i] = view.to_camera(world[i]);
    Polygon p;
    if (clip(cam.data(), n, view, p) == 0) return;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int i = 0; i < n; ++i) c += cam[i];
    p.depth = (c / n).norm();
    const double x = p.depth / visibility_m * 128.0;
    const double a = fog_scale * (x >= 1024.0 ? lut[1024] : lut[static_cast<std::size_t>(x)]);
    p.colour = lerp(colour, env.fog_colour, a);
    polys.push_back(p);
  }

  void draw(cv::Mat& img, bool sort, cv::Mat* coverage = nullptr) {
    // Far to near when sorting: a stable sort of the polygons' indices (the polygons are large
    // to move), so equal depths keep the order they were added in.
    order.resize(polys.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::uint32_t>(i);
    if (sort) {
      std::stable_sort(order.begin(), order.end(),
                       [this](std::uint32_t a, std::uint32_t b) { return polys[a].depth > polys[b].depth; });
    }
    std::array<cv::Point, Polygon::kMaxVertices> pts;
    for (const std::uint32_t index : order) {
      const Polygon& p = polys[index];
      for (int i = 0; i < p.n; ++i) pts[i] = view.to_pixel_fixed(p.v[i]);
      // cv::fillConvexPoly(LINE_8)'s bytes, its Scalar rounded as it rounds it (polygon_fill.hpp).
      const std::uint8_t colour[3] = {cv::saturate_cast<std::uint8_t>(p.colour[0]), cv::saturate_cast<std::uint8_t>(p.colour[1]),
                                      cv::saturate_cast<std::uint8_t>(p.colour[2])};
      detail::fill_convex_poly(img, pts.data(), p.n, colour, kPolySubpixelBits, coverage);
    }
    polys.clear();
  }
};

}  // namespace

cv::Mat Camera::render_color(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& attitude,
                             double t_s) const {
  const Impl& im = *impl_;
  const detail::Environment& env = im.env;
  const int ss = params_.supersample;
  View view;
  view.w = params_.width * ss;
  view.h = params_.height * ss;
  view.f = focal_px_ * ss;
  view.cx = 0.5 * (view.w - 1);
  view.cy = 0.5 * (view.h - 1);
  view.guard = 3.0 * 0.5 * view.w / view.f + 3.0 * 0.5 * view.h / view.f;
  view.slope_x = (view.cx + kCullMargin_px) / view.f;
  view.slope_y = (view.cy + kCullMargin_px) / view.f;
  const Eigen::Matrix3d world_from_body = attitude.normalized().toRotationMatrix();
  const Eigen::Matrix3d world_from_cam = world_from_body * body_from_camera(params_.uptilt_deg * kDegToRad);
  view.cam_from_world = world_from_cam.transpose();
  view.centre = position_m + world_from_body * params_.offset_body_m;
  const Eigen::Vector3d& C = view.centre;

  Scratch& scr = scratch();
  cv::Mat& img = scr.img;
  img.create(view.h, view.w, CV_8UC3);
  cv::Mat& ground_mask = zeroed(scr.ground_mask, view.h, view.w, CV_8U);
  cv::Mat& ground_fog = scr.ground_fog;
  ground_fog.create(view.h, view.w, CV_32F);

  // The polygons come first, each pixel they write marked in `covered`: they are opaque, so
  // the background and the ground are computed only where none fell (a third of a frame's
  // pixels on a race course). The pixels are those of drawing them last.
  cv::Mat& covered = zeroed(scr.covered, view.h, view.w, CV_8U);
  Painter painter{view, env, {}, {}};
  painter.polys.reserve(256);
  const float* lut = im.fog_lut.data();

  // 1. The stadium: advertising boards on the field border, stands rising behind them.
  {
    const double x0 = scene_.field_x_min, x1 = scene_.field_x_max, y0 = scene_.field_y_min, y1 = scene_.field_y_max;
    // Corners of the field, counter-clockwise, and the outward direction of each corner.
    const std::array<Eigen::Vector2d, 4> corner = {Eigen::Vector2d(x0, y0), Eigen::Vector2d(x1, y0),
                                                   Eigen::Vector2d(x1, y1), Eigen::Vector2d(x0, y1)};
    const std::array<Eigen::Vector2d, 4> out = {Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, -1),
                                                Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, 1)};
    constexpr int kTiers = 4;
    for (int side = 0; side < 4; ++side) {
      const int n = (side + 1) % 4;
      const Eigen::Vector2d a = corner[side], b = corner[n];
      const Eigen::Vector2d edge = b - a;
      const Eigen::Vector3d inward = Eigen::Vector3d(-edge.y(), edge.x(), 0).normalized();
      for (int tier = 0; tier < kTiers; ++tier) {
        const double f0 = double(tier) / kTiers, f1 = double(tier + 1) / kTiers;
        const auto at = [&](const Eigen::Vector2d& c, const Eigen::Vector2d& o, double f) {
          const Eigen::Vector2d p = c + o * (kStandDepth_m * f);
          return Eigen::Vector3d(p.x(), p.y(), kBoardHeight_m + (kStandTop_m - kBoardHeight_m) * f);
        };
        const std::array<Eigen::Vector3d, 4> q = {at(a, out[side], f0), at(b, out[n], f0), at(b, out[n], f1), at(a, out[side], f1)};
        const Eigen::Vector3d normal = (inward * (kStandTop_m - kBoardHeight_m) + Eigen::Vector3d::UnitZ() * kStandDepth_m).normalized();
        if (normal.dot(C - q[0]) <= 0) continue;
        painter.add(q.data(), 4, painter.lit(tier % 2 ? env.stand_a : env.stand_b, normal, false), 1.0, lut, env.visibility_m);
      }
      {  // The roof over the stands: a dark canopy seen from below, for the skyline.
        const auto roof = [&](const Eigen::Vector2d& c, const Eigen::Vector2d& o, double reach) {
          const Eigen::Vector2d p = c + o * reach;
          return Eigen::Vector3d(p.x(), p.y(), kStandTop_m + 2.5);
        };
        const std::array<Eigen::Vector3d, 4> q = {roof(a, out[side], kStandDepth_m * 0.55), roof(b, out[n], kStandDepth_m * 0.55),
                                                  roof(b, out[n], kStandDepth_m * 1.05), roof(a, out[side], kStandDepth_m * 1.05)};
        if (C.z() < q[0].z()) painter.add(q.data(), 4, painter.lit(env.roof, -Eigen::Vector3d::UnitZ(), false), 1.0, lut, env.visibility_m);
      }
      // Boards in 10 m panels of alternating sponsors.
      if (inward.dot(C - Eigen::Vector3d(a.x(), a.y(), 0)) > 0) {
        const int panels = std::max(1, static_cast<int>(std::ceil(edge.norm() / 10.0)));
        for (int i = 0; i < panels; ++i) {
          const Eigen::Vector2d p = a + edge * (double(i) / panels), r = a + edge * (double(i + 1) / panels);
          const std::array<Eigen::Vector3d, 4> q = {Eigen::Vector3d(p.x(), p.y(), 0), Eigen::Vector3d(r.x(), r.y(), 0),
                                                    Eigen::Vector3d(r.x(), r.y(), kBoardHeight_m),
                                                    Eigen::Vector3d(p.x(), p.y(), kBoardHeight_m)};
          painter.add(q.data(), 4, painter.lit((i + side) % 2 ? env.board_a : env.board_b, inward, env.stadium_lights),
                      env.stadium_lights ? 0.6 : 1.0, lut, env.visibility_m);
        }
      }
      if (env.stadium_lights) {  // floodlight banks along the top of the stands
        const int lights = std::max(1, static_cast<int>(edge.norm() / 20.0));
        for (int i = 0; i < lights; ++i) {
          const Eigen::Vector2d m = a + edge * ((i + 0.5) / lights);
          const Eigen::Vector3d base(m.x() - inward.x() * kStandDepth_m, m.y() - inward.y() * kStandDepth_m, kStandTop_m + 1.0);
          const Eigen::Vector3d along = Eigen::Vector3d(edge.x(), edge.y(), 0).normalized();
          const std::array<Eigen::Vector3d, 4> q = {base - along * 1.5, base + along * 1.5,
                                                    base + along * 1.5 + Eigen::Vector3d(0, 0, 1.2),
                                                    base - along * 1.5 + Eigen::Vector3d(0, 0, 1.2)};
          painter.add(q.data(), 4, cv::Vec3d(225, 250, 255), 0.0, lut, env.visibility_m);
        }
      }
    }
    painter.draw(img, true, &covered);
  }

  // 2. Gates and markers, far to near (painter's algorithm on the clipped polygons).
  {
    const double gate_fog = env.lit_gates ? 0.35 : 1.0;  // lit gates shine through the dark
    for (const Box& b : im.bars) {
      if (view.sphere_unseen(b.centre, b.radius())) continue;
      box_faces(b, C, true, [&](const Eigen::Vector3d* q, const Eigen::Vector3d& n) {
        painter.add(q, 4, painter.lit(env.gate_colour, n, true), gate_fog, lut, env.visibility_m);
      });
    }
    for (const Box& b : im.posts) {
      if (view.sphere_unseen(b.centre, b.radius())) continue;
      box_faces(b, C, true, [&](const Eigen::Vector3d* q, const Eigen::Vector3d& n) {
        painter.add(q, 4, painter.lit(env.post_colour, n, false), 1.0, lut, env.visibility_m);
      });
    }
    for (const auto* list : {&scene_.left_markers, &scene_.right_markers}) {
      for (const auto& m : *list) {
        const Eigen::Vector3d mid = m + Eigen::Vector3d(0, 0, 0.5 * kMarkerHeight_m);
        if (view.sphere_unseen(mid, std::hypot(0.5 * kMarkerHeight_m, 0.5 * kMarkerWidth_m))) continue;
        Eigen::Vector3d to_eye = C - m;
        to_eye.z() = 0;
        if (to_eye.norm() < 1e-6) continue;
        const Eigen::Vector3d across = Eigen::Vector3d(-to_eye.y(), to_eye.x(), 0).normalized() * (0.5 * kMarkerWidth_m);
        const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
        const std::array<Eigen::Vector3d, 4> low = {m - across, m + across, m + across + up * kMarkerTipFrom_m,
                                                    m - across + up * kMarkerTipFrom_m};
        const std::array<Eigen::Vector3d, 4> high = {low[3], low[2], m + across + up * kMarkerHeight_m,
                                                     m - across + up * kMarkerHeight_m};
        const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
        painter.add(low.data(), 4, painter.lit(env.marker_low, zero, false), 1.0, lut, env.visibility_m);
        painter.add(high.data(), 4, painter.lit(env.marker_high, zero, true), env.lit_gates ? 0.35 : 1.0, lut,
                    env.visibility_m);
      }
    }
    painter.draw(img, true, &covered);
  }

  // 3. Background, per pixel: the ray of pixel (x, y) is d = d0 + x * dx + y * dy (world).
  //    Above the horizon: sky gradient, sun, clouds. Below it: where the ray meets the field
  //    (masked for the textured ground), else the ground outside the stadium.
  const Eigen::Vector3d d0 = world_from_cam * Eigen::Vector3d(-view.cx / view.f, -view.cy / view.f, 1.0);
  const Eigen::Vector3d dx = world_from_cam.col(0) / view.f, dy = world_from_cam.col(1) / view.f;
  detail::BackgroundFrame bg;
  bg.env = &env;
  bg.centre = C;
  bg.d0 = d0;
  bg.dx = dx;
  bg.dy = dy;
  bg.field_x_min = scene_.field_x_min;
  bg.field_x_max = scene_.field_x_max;
  bg.field_y_min = scene_.field_y_min;
  bg.field_y_max = scene_.field_y_max;
  bg.clouds = &im.clouds;
  bg.cloud_scale = 1.0 / im.cloud_texel_m;
  bg.cloud_height_m = kCloudHeight_m;
  bg.fog_lut = im.fog_lut.data();
  bg.cos_sun_disc = std::cos(1.8 * kDegToRad);
  const detail::FieldBox field = detail::draw_background(bg, &covered, img, ground_mask, ground_fog);
  const int gx0 = field.x0, gx1 = field.x1, gy0 = field.y0, gy1 = field.y1;
  for (const Eigen::Vector3d& sd : im.stars) {
    const Eigen::Vector3d pc = view.cam_from_world * sd;
    if (pc.z() <= 0) continue;
    const int u = static_cast<int>(std::lround(view.cx + view.f * pc.x() / pc.z()));
    const int v = static_cast<int>(std::lround(view.cy + view.f * pc.y() / pc.z()));
    if (u < 0 || v < 0 || u >= view.w || v >= view.h || ground_mask.at<std::uint8_t>(v, u) || covered.at<std::uint8_t>(v, u)) continue;
    img.at<cv::Vec3b>(v, u) = cv::Vec3b(230, 230, 220);
  }

  // 4. Ground: the field texture by the homography texture -> image, for the masked pixels.
  if (gx1 >= gx0) {
    const detail::GroundTexture& tex = im.ground;
    Eigen::Matrix3d world_plane;  // (X, Y, 1) on z = 0 -> camera coordinates
    world_plane.col(0) = view.cam_from_world.col(0);
    world_plane.col(1) = view.cam_from_world.col(1);
    world_plane.col(2) = -view.cam_from_world * C;
    Eigen::Matrix3d K;
    K << view.f, 0, view.cx - gx0, 0, view.f, view.cy - gy0, 0, 0, 1;  // into the ground ROI
    Eigen::Matrix3d tex_to_world;
    tex_to_world << tex.texel_m, 0, scene_.field_x_min + 0.5 * tex.texel_m, 0, -tex.texel_m,
        scene_.field_y_max - 0.5 * tex.texel_m, 0, 0, 1;
    const Eigen::Matrix3d H = K * world_plane * tex_to_world;
    cv::Matx33d Hcv;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hcv(r, c) = H(r, c);
    const cv::Rect roi(gx0, gy0, gx1 - gx0 + 1, gy1 - gy0 + 1);
    // The texture warped into the ROI: with AVX2 a row at a time below (ground_warp.hpp, the
    // same bytes), otherwise by cv::warpPerspective into `warped`.
    const bool sampled = detail::ground_warp_uses_avx2();
    std::optional<detail::GroundWarp> warp;
    cv::Mat warped;
    if (sampled) {
      warp.emplace(tex.bgr, Hcv, roi.width, roi.height);
      scr.warped_row.resize(3 * static_cast<std::size_t>(roi.width) + detail::GroundWarp::kRowSlack);
    } else {
      scr.warped.create(view.h, view.w, CV_8UC3);
      warped = scr.warped(cv::Rect(0, 0, roi.width, roi.height));  // create() keeps it
      cv::warpPerspective(tex.bgr, warped, cv::Mat(Hcv), roi.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    }

    // Cast shadows of gates and markers on the ground (union of projected faces).
    cv::Mat shadow;  // empty: no shadows
    if (env.shadow > 0 && env.sun_dir.z() > 0.05) {
      shadow = zeroed(scr.shadow, view.h, view.w, CV_8U);
      const Eigen::Vector3d L = env.sun_dir;
      const auto onto_ground = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(p - L * (p.z() / L.z())); };
      // A point within r of a box's centre casts its shadow within r (1 + |L| / L.z) of the
      // centre's shadow.
      const double shadow_spread = 1.0 + L.norm() / L.z();
      for (const auto* boxes : {&im.bars, &im.posts}) {
        for (const Box& b : *boxes) {
          if (view.sphere_unseen(onto_ground(b.centre), b.radius() * shadow_spread)) continue;
          box_faces(b, C, false, [&](const Eigen::Vector3d* q, const Eigen::Vector3d&) {
            const std::array<Eigen::Vector3d, 4> s = {onto_ground(q[0]), onto_ground(q[1]), onto_ground(q[2]), onto_ground(q[3])};
            painter.add(s.data(), 4, cv::Vec3d(255, 255, 255), 0.0, lut, env.visibility_m);
          });
        }
      }
      Eigen::Vector3d across(-L.y(), L.x(), 0);
      if (across.norm() > 1e-6) {
        across = across.normalized() * (0.5 * kMarkerWidth_m);
        for (const auto* list : {&scene_.left_markers, &scene_.right_markers}) {
          for (const auto& m : *list) {
            const Eigen::Vector3d top = onto_ground(m + Eigen::Vector3d(0, 0, kMarkerHeight_m));
            if (view.sphere_unseen(0.5 * (m + top), 0.5 * (top - m).norm() + 0.5 * kMarkerWidth_m)) continue;
            const std::array<Eigen::Vector3d, 4> s = {m - across, m + across, top + across, top - across};
            painter.add(s.data(), 4, cv::Vec3d(255, 255, 255), 0.0, lut, env.visibility_m);
          }
        }
      }
      painter.draw(shadow, false);
    }
    const float shadow_gain = static_cast<float>(env.shadow / 255.0);
    const cv::Vec3f fogc(env.fog_colour);
    std::uint8_t* row_bgr = scr.warped_row.data();
    for (int y = 0; y < roi.height; ++y) {
      auto* dst = img.ptr<cv::Vec3b>(y + gy0) + gx0;
      const auto* mask = ground_mask.ptr<std::uint8_t>(y + gy0) + gx0;
      const auto* fog = ground_fog.ptr<float>(y + gy0) + gx0;
      const std::uint8_t* sh = shadow.empty() ? nullptr : shadow.ptr<std::uint8_t>(y + gy0) + gx0;
      if (sampled) {  // the row, then the loop below eight pixels at a time
        warp->row(y, row_bgr, mask);  // only the pixels drawn below are sampled
        detail::blend_ground_row(row_bgr, reinterpret_cast<std::uint8_t*>(dst), mask, fog, sh, shadow_gain, fogc, roi.width);
        continue;
      }
      const auto* src = warped.ptr<cv::Vec3b>(y);
      for (int x = 0; x < roi.width; ++x) {
        if (!mask[x]) continue;
        dst[x] = detail::blend_ground_pixel(src[x], sh != nullptr, sh ? sh[x] : 0, shadow_gain, fog[x], fogc);
      }
    }
  }

  // 5. Rain: seeded streaks, a new set each camera frame (60 Hz) so (seed, t) fixes the image.
  if (env.rain_streaks_per_kpx > 0) {
    const auto frame = static_cast<std::uint64_t>(std::floor(t_s * 60.0 + 1e-6));
    std::uint64_t s = seed_ * 0xD1B54A32D192ED03ull + frame;
    const int count = static_cast<int>(std::lround(env.rain_streaks_per_kpx * params_.width * params_.height / 1000.0));
    cv::Mat& streaks = zeroed(scr.streaks, view.h, view.w, CV_8U);
    const int thickness = std::max(1, ss / 2);
    for (int i = 0; i < count; ++i) {
      const double x = uniform01(s) * view.w * 1.2 - 0.1 * view.w, y = uniform01(s) * view.h * 1.1 - 0.1 * view.h;
      const double len = (0.05 + 0.1 * uniform01(s)) * view.h;
      const int strength = 120 + static_cast<int>(135 * uniform01(s));
      constexpr double scale = 1 << kPolySubpixelBits;
      cv::line(streaks, cv::Point(int(x * scale), int(y * scale)), cv::Point(int((x - 0.2 * len) * scale), int((y + len) * scale)),
               cv::Scalar(strength), thickness, cv::LINE_AA, kPolySubpixelBits);
    }
    const cv::Vec3f drop(215, 215, 212);
    for (int y = 0; y < view.h; ++y) {
      auto* px = img.ptr<cv::Vec3b>(y);
      const auto* m = streaks.ptr<std::uint8_t>(y);
      for (int x = 0; x < view.w; ++x) {
        if (!m[x]) continue;
        const float a = 0.55f * m[x] / 255.0f;
        px[x] = cv::Vec3f(px[x]) * (1.0f - a) + drop * a;
      }
    }
  }

  if (ss == 1) return img.clone();  // img is this thread's scratch
  cv::Mat out;
  detail::downsample_area(img, ss, out);  // cv::resize(INTER_AREA)'s bytes (downsample.hpp)
  return out;
}

cv::Mat Camera::render_gray(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& attitude, double t_s) const {
  cv::Mat gray;
  if (params_.network_input == NetworkInput::Red)
    cv::extractChannel(render_color(position_m, attitude, t_s), gray, 2);  // BGR: red is channel 2
  else
    cv::cvtColor(render_color(position_m, attitude, t_s), gray, cv::COLOR_BGR2GRAY);
  return gray;
}

NetworkInput parse_network_input(const std::string& text) {
  if (text == "luma") return NetworkInput::Luma;
  if (text == "red") return NetworkInput::Red;
  throw RenderError("camera input '" + text + "': expected luma or red");
}

const char* network_input_name(NetworkInput input) { return input == NetworkInput::Red ? "red" : "luma"; }

}  // namespace cfn::render
