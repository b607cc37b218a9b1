#include "host_sim/render/condition.hpp"

#include "host_sim/render/environment.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace cfn::render {

std::string_view condition_name(Condition c) {
  switch (c) {
    case Condition::grass: return "grass";
    case Condition::grass_hd: return "grass-hd";
    case Condition::mud: return "mud";
    case Condition::snow: return "snow";
    case Condition::fog: return "fog";
    case Condition::rain: return "rain";
    case Condition::sunrise: return "sunrise";
    case Condition::night: return "night";
  }
  throw RenderError("condition_name: Condition value " + std::to_string(static_cast<int>(c)) +
                    " is not one of the eight conditions");
}

Condition parse_condition(std::string_view name) {
  for (Condition c : kAllConditions) {
    if (condition_name(c) == name) return c;
  }
  std::string valid;
  for (Condition c : kAllConditions) {
    if (!valid.empty()) valid += ", ";
    valid += condition_name(c);
  }
  throw RenderError("unknown condition '" + std::string(name) + "' (valid: " + valid + ")");
}

namespace detail {
namespace {

Eigen::Vector3d sun_from(double elevation_deg, double azimuth_deg) {
  // azimuth counter-clockwise from east (+x), as yaw in the world frame.
  const double el = elevation_deg * M_PI / 180.0, az = azimuth_deg * M_PI / 180.0;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

// The texture's working images, kept per thread from one texture to the next. A race builds
// its camera, and so its texture, at every reset; images of a field's size (13.6 MB for a
// 1420 x 800 float texture, 38 MB for grass-hd's) allocated afresh each time came from the
// kernel page by page, which was about two thirds of building a texture. Three images serve
// every condition (five with rain), so that the first texture a thread builds touches no more
// fresh pages than it must. Each image is written whole before it is read, so a texture does
// not depend on what the thread built before it
// (RenderConditions.AGroundTextureDoesNotDependOnTheTexturesBuiltBeforeIt).
struct Workspace {
  cv::Mat img;       // CV_32FC3, the texture being built
  cv::Mat noise;     // fractal_noise's octaves summed, then its result
  cv::Mat scratch;   // one octave of noise; grain's result
  cv::Mat gray;      // rain's desaturation: the luma ...
  cv::Mat gray_bgr;  // ... as three channels
};

Workspace& workspace() {
  thread_local Workspace ws;
  return ws;
}

// Smooth value noise in [-1, 1]: a random grid of cell_px spacing, bicubically upsampled.
void smooth_noise(cv::Size size, double cell_px, cv::RNG& rng, cv::Mat& out) {
  const int gw = std::max(2, static_cast<int>(size.width / cell_px) + 2);
  const int gh = std::max(2, static_cast<int>(size.height / cell_px) + 2);
  cv::Mat grid(gh, gw, CV_32F);
  rng.fill(grid, cv::RNG::UNIFORM, -1.0, 1.0);
  cv::resize(grid, out, size, 0, 0, cv::INTER_CUBIC);
}

// Sum of octaves: cell sizes cell_px, cell_px/2, ...; amplitudes halve. The operations of the
// expressions `sum += amp * octave` and `sum / norm` (a scaled copy, an add; a scaled copy),
// written out so that they land in the workspace's images.
const cv::Mat& fractal_noise(Workspace& ws, cv::Size size, double cell_px, int octaves, cv::RNG& rng) {
  ws.noise.create(size, CV_32F);
  ws.noise.setTo(cv::Scalar::all(0));
  double amp = 1.0, norm = 0.0;
  for (int o = 0; o < octaves; ++o) {
    smooth_noise(size, std::max(1.0, cell_px), rng, ws.scratch);
    ws.scratch.convertTo(ws.scratch, CV_32F, amp);
    cv::add(ws.noise, ws.scratch, ws.noise);
    norm += amp;
    amp *= 0.5;
    cell_px *= 0.5;
  }
  ws.noise.convertTo(ws.noise, CV_32F, 1.0 / norm);
  return ws.noise;
}

const cv::Mat& grain(Workspace& ws, cv::Size size, cv::RNG& rng) {
  ws.scratch.create(size, CV_32F);
  rng.fill(ws.scratch, cv::RNG::UNIFORM, -1.0, 1.0);
  return ws.scratch;
}

// Multiplies each channel of a CV_32FC3 image by (1 + gain * noise).
void modulate(cv::Mat& img, const cv::Mat& noise, cv::Vec3d gain) {
  for (int y = 0; y < img.rows; ++y) {
    auto* p = img.ptr<cv::Vec3f>(y);
    const float* n = noise.ptr<float>(y);
    for (int x = 0; x < img.cols; ++x) {
      for (int c = 0; c < 3; ++c) p[x][c] *= static_cast<float>(1.0 + gain[c] * n[x]);
    }
  }
}

// A football pitch painted on the field, in texel coordinates. Line width 0.12 m.
void paint_pitch(cv::Mat& img, const Scene& s, double texel_m, cv::Scalar colour) {
  const auto tx = [&](double x) { return (x - s.field_x_min) / texel_m - 0.5; };
  const auto ty = [&](double y) { return (s.field_y_max - y) / texel_m - 0.5; };
  const int shift = 4;
  const auto pt = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround(tx(x) * 16)), static_cast<int>(std::lround(ty(y) * 16)));
  };
  const int th = std::max(1, static_cast<int>(std::lround(0.12 / texel_m)));
  const double inset = 4.0;
  const double x0 = s.field_x_min + inset, x1 = s.field_x_max - inset;
  const double y0 = s.field_y_min + inset, y1 = s.field_y_max - inset;
  const double xc = 0.5 * (x0 + x1), yc = 0.5 * (y0 + y1);
  const auto line = [&](double ax, double ay, double bx, double by) {
    cv::line(img, pt(ax, ay), pt(bx, by), colour, th, cv::LINE_AA, shift);
  };
  const auto box = [&](double ax, double ay, double bx, double by) {
    line(ax, ay, bx, ay); line(bx, ay, bx, by); line(bx, by, ax, by); line(ax, by, ax, ay);
  };
  box(x0, y0, x1, y1);
  line(xc, y0, xc, y1);
  const double half_w = std::min(20.16, 0.45 * (y1 - y0));
  const double depth = std::min(16.5, 0.2 * (x1 - x0));
  box(x0, yc - half_w, x0 + depth, yc + half_w);
  box(x1 - depth, yc - half_w, x1, yc + half_w);
  box(x0, yc - 0.45 * half_w, x0 + 0.33 * depth, yc + 0.45 * half_w);
  box(x1 - 0.33 * depth, yc - 0.45 * half_w, x1, yc + 0.45 * half_w);
  const int r = static_cast<int>(std::lround(std::min(9.15, 0.2 * (y1 - y0)) / texel_m * 16));
  cv::circle(img, pt(xc, yc), r, colour, th, cv::LINE_AA, shift);
  cv::circle(img, pt(xc, yc), 3 * 16, colour, cv::FILLED, cv::LINE_AA, shift);
}

// Mown grass: stripes every stripe_m along x (and along y too when checker), noise, grain.
void grass_base(Workspace& ws, cv::Size size, double texel_m, double x_min, bool hd, cv::RNG& rng) {
  cv::Mat& img = ws.img;
  img.create(size, CV_32FC3);
  img.setTo(cv::Scalar(48, 128, 62));
  const double stripe_m = 6.0;
  for (int y = 0; y < size.height; ++y) {
    auto* p = img.ptr<cv::Vec3f>(y);
    const int sy = static_cast<int>(std::floor(y * texel_m / stripe_m));
    for (int x = 0; x < size.width; ++x) {
      const int sx = static_cast<int>(std::floor((x_min + x * texel_m - x_min) / stripe_m));
      const bool light = hd ? ((sx + sy) % 2 == 0) : (sx % 2 == 0);
      p[x] *= light ? 1.14f : 0.88f;
    }
  }
  const double px_per_m = 1.0 / texel_m;
  modulate(img, fractal_noise(ws, size, 12.0 * px_per_m, hd ? 4 : 2, rng), {0.10, 0.10, 0.10});
  if (hd) {
    // Yellowish dry patches (more red, less blue) and darker clumps.
    modulate(img, fractal_noise(ws, size, 5.0 * px_per_m, 3, rng), {-0.25, 0.02, 0.35});
    modulate(img, grain(ws, size, rng), {0.22, 0.22, 0.22});
  } else {
    modulate(img, grain(ws, size, rng), {0.06, 0.06, 0.06});
  }
}

}  // namespace

Environment environment_of(Condition c) {
  Environment e;
  // Shared defaults: a clear day.
  e.sky_zenith = {235, 160, 90};
  e.sky_horizon = {250, 222, 195};
  e.fog_colour = {235, 215, 195};
  e.visibility_m = 600.0;
  e.sun_dir = sun_from(55.0, 200.0);
  e.sun_colour = {255, 255, 255};
  e.ambient = 0.55;
  e.diffuse = 0.5;
  e.shadow = 0.45;
  e.gate_colour = {30, 105, 255};
  e.post_colour = {95, 92, 90};
  e.marker_low = {40, 50, 230};
  e.marker_high = {245, 245, 245};
  e.board_a = {190, 80, 25};
  e.board_b = {35, 35, 200};
  e.stand_a = {140, 96, 66};   // blue seats
  e.stand_b = {132, 128, 124};  // concrete
  e.roof = {78, 76, 74};
  e.outside_ground = {55, 95, 65};
  switch (c) {
    case Condition::grass: break;
    case Condition::grass_hd:
      e.sky_zenith = {225, 140, 65};
      e.clouds = true;
      break;
    case Condition::mud:
      e.sky_zenith = {150, 150, 146};
      e.sky_horizon = {188, 188, 184};
      e.fog_colour = {180, 180, 176};
      e.visibility_m = 250.0;
      e.sky_fog = 0.2;
      e.sun_dir = sun_from(40.0, 200.0);
      e.ambient = 0.85;
      e.diffuse = 0.15;
      e.shadow = 0.0;
      e.clouds = true;
      break;
    case Condition::snow:
      e.sky_zenith = {226, 206, 190};
      e.sky_horizon = {242, 237, 232};
      e.fog_colour = {238, 234, 230};
      e.visibility_m = 300.0;
      e.sun_dir = sun_from(30.0, 200.0);
      e.sun_colour = {255, 250, 245};
      e.ambient = 0.65;
      e.diffuse = 0.35;
      e.shadow = 0.3;
      e.outside_ground = {225, 225, 225};
      break;
    case Condition::fog:
      e.sky_zenith = e.sky_horizon = e.fog_colour = {206, 206, 200};
      e.visibility_m = 22.0;
      e.sky_fog = 1.0;
      e.ambient = 0.8;
      e.diffuse = 0.2;
      e.shadow = 0.0;
      break;
    case Condition::rain:
      e.sky_zenith = {112, 106, 100};
      e.sky_horizon = {152, 147, 142};
      e.fog_colour = {142, 140, 137};
      e.visibility_m = 90.0;
      e.sky_fog = 0.4;
      e.ambient = 0.75;
      e.diffuse = 0.1;
      e.shadow = 0.0;
      e.rain_streaks_per_kpx = 1.6;
      e.clouds = true;
      break;
    case Condition::sunrise:
      e.sky_zenith = {125, 62, 42};
      e.sky_horizon = {95, 165, 255};
      e.fog_colour = {130, 175, 240};
      e.visibility_m = 400.0;
      e.sun_dir = sun_from(11.0, -22.0);  // low in the east-south-east, just above the stands
      e.sun_colour = {120, 185, 255};
      e.sun_disc = true;
      e.ambient = 0.38;
      e.diffuse = 0.95;
      e.shadow = 0.55;
      break;
    case Condition::night:
      e.sky_zenith = {22, 9, 4};
      e.sky_horizon = {52, 32, 22};
      e.fog_colour = {10, 8, 6};  // darkness: light from the stadium falls off with distance
      e.visibility_m = 45.0;
      e.sun_dir = sun_from(80.0, 90.0);  // the floodlights, roughly overhead
      e.sun_colour = {255, 235, 215};
      e.ambient = 0.2;
      e.diffuse = 0.25;
      e.shadow = 0.0;
      e.gate_colour = {80, 215, 255};
      e.marker_low = {30, 30, 90};
      e.marker_high = {120, 255, 120};
      e.lit_gates = true;
      e.stadium_lights = true;
      e.stars = true;
      e.board_a = {140, 70, 30};
      e.board_b = {40, 40, 150};
      e.stand_a = {60, 40, 30};
      e.stand_b = {60, 55, 52};
      e.roof = {20, 18, 16};
      e.outside_ground = {12, 18, 12};
      break;
  }
  return e;
}

GroundTexture make_ground_texture(Condition c, const Scene& s, std::uint64_t seed) {
  GroundTexture out;
  const double w_m = s.field_x_max - s.field_x_min, h_m = s.field_y_max - s.field_y_min;
  // Fine enough for 0.12 m lines on a 120 m field; capped so big fields stay in memory.
  const double base = c == Condition::grass_hd ? 0.06 : 0.1;
  out.texel_m = std::max(base, std::max(w_m, h_m) / 2400.0);
  const cv::Size size(std::max(2, static_cast<int>(std::ceil(w_m / out.texel_m))),
                      std::max(2, static_cast<int>(std::ceil(h_m / out.texel_m))));
  cv::RNG rng(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(c) + 1);
  const double px_per_m = 1.0 / out.texel_m;
  const Environment env = environment_of(c);
  Workspace& ws = workspace();
  cv::Mat& img = ws.img;
  cv::Scalar line_colour(232, 236, 232);
  switch (c) {
    case Condition::mud: {
      img.create(size, CV_32FC3);
      img.setTo(cv::Scalar(48, 78, 108));
      modulate(img, fractal_noise(ws, size, 10.0 * px_per_m, 4, rng), {0.30, 0.30, 0.30});
      modulate(img, fractal_noise(ws, size, 4.0 * px_per_m, 2, rng), {-0.15, 0.05, 0.20});
      modulate(img, grain(ws, size, rng), {0.12, 0.12, 0.12});
      // Puddles: grey-blue reflections of the overcast sky where low-frequency noise peaks.
      const cv::Mat& wet = fractal_noise(ws, size, 14.0 * px_per_m, 2, rng);
      for (int y = 0; y < size.height; ++y) {
        auto* p = img.ptr<cv::Vec3f>(y);
        const float* n = wet.ptr<float>(y);
        for (int x = 0; x < size.width; ++x) {
          const float a = std::clamp((n[x] - 0.28f) * 8.0f, 0.0f, 1.0f);
          p[x] = p[x] * (1.0f - a) + cv::Vec3f(120, 118, 110) * a;
        }
      }
      line_colour = cv::Scalar(150, 165, 175);  // worn, mud-stained lines
      break;
    }
    case Condition::snow: {
      img.create(size, CV_32FC3);
      img.setTo(cv::Scalar(246, 242, 238));
      // Blue-grey drifts and a little sparkle.
      modulate(img, fractal_noise(ws, size, 8.0 * px_per_m, 3, rng), {0.02, -0.04, -0.07});
      modulate(img, grain(ws, size, rng), {0.03, 0.03, 0.03});
      line_colour = cv::Scalar(60, 60, 205);  // red lines, as painted on snow pitches
      break;
    }
    default: grass_base(ws, size, out.texel_m, s.field_x_min, c == Condition::grass_hd, rng);
  }
  paint_pitch(img, s, out.texel_m, line_colour);
  if (c == Condition::rain) {
    // Wet grass: darker and less saturated.
    cv::cvtColor(img, ws.gray, cv::COLOR_BGR2GRAY);
    cv::cvtColor(ws.gray, ws.gray_bgr, cv::COLOR_GRAY2BGR);
    cv::addWeighted(img, 0.65, ws.gray_bgr, 0.35, 0.0, img);  // what `img = 0.65 * img + 0.35 * gray` does
    img *= 0.72;
  }
  // Bake the light: a horizontal surface sees ambient + diffuse * sin(sun elevation).
  const double shade = env.ambient + env.diffuse * std::max(0.0, env.sun_dir.z());
  cv::multiply(img, cv::Scalar(env.sun_colour[0] / 255.0 * shade, env.sun_colour[1] / 255.0 * shade,
                               env.sun_colour[2] / 255.0 * shade),
               img);
  if (c == Condition::night) img *= 0.55;
  // One spare row after the texture: GroundWarp's vector loop reads a texel and its right
  // neighbour as 8 bytes, so 5 past the last texel.
  cv::Mat storage(size.height + 1, size.width, CV_8UC3, cv::Scalar::all(0));
  out.bgr = storage.rowRange(0, size.height);
  img.convertTo(out.bgr, CV_8UC3);
  CV_Assert(out.bgr.data == storage.data);  // converted in place, not reallocated
  return out;
}

}  // namespace detail
}  // namespace cfn::render
