// `cfn render contact-sheet` and `cfn render view`: the onboard camera from the command line
// (docs/camera.md).
#include "tools/cfn/registry.hpp"

#if __has_include(<opencv2/core.hpp>)  // cfn_render is only built where OpenCV is found

#include "host_sim/render/contact_sheet.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <memory>
#include <string>

namespace {

using namespace cfn;

struct SheetOptions {
  std::string out = "docs/conditions.png";
  render::ContactSheetOptions sheet;
};

struct ViewOptions {
  std::string out;
  std::string condition = "grass";
  int width = 320;
  int height = 240;
  bool gray = false;
  std::uint64_t seed = 1;
  double t_s = 0.0;
};

void register_render_commands(CLI::App& app) {
  CLI::App* render = app.add_subcommand("render", "Onboard camera: contact sheet of the eight conditions, single views");
  render->require_subcommand(1);

  auto sheet = std::make_shared<SheetOptions>();
  CLI::App* cs = render->add_subcommand("contact-sheet", "Write a PNG with all eight conditions of the demo scene");
  cs->add_option("--out", sheet->out, "PNG file to write")->capture_default_str();
  cs->add_option("--seed", sheet->sheet.seed, "texture / rain seed")->capture_default_str();
  cs->add_option("--t", sheet->sheet.t_s, "simulated time in s (rain frame)")->capture_default_str();
  cs->add_option("--columns", sheet->sheet.columns, "tiles per row")->capture_default_str()->check(CLI::Range(1, 8));
  cs->callback([sheet] {
    render::write_contact_sheet(sheet->out, render::demo_scene(), render::demo_pose(), sheet->sheet);
    std::printf("wrote %s\n", sheet->out.c_str());
  });

  auto view = std::make_shared<ViewOptions>();
  CLI::App* v = render->add_subcommand("view", "Render one view of the demo scene from its start pose");
  v->add_option("--out", view->out, "PNG file to write")->required();
  v->add_option("--condition", view->condition,
                "grass, grass-hd, mud, snow, fog, rain, sunrise or night")->capture_default_str();
  v->add_option("--width", view->width, "pixels")->capture_default_str();
  v->add_option("--height", view->height, "pixels")->capture_default_str();
  v->add_flag("--gray", view->gray, "the network's gray view (default size 64x48 unless given)");
  v->add_option("--seed", view->seed, "texture / rain seed")->capture_default_str();
  v->add_option("--t", view->t_s, "simulated time in s")->capture_default_str();
  v->callback([view, v] {
    render::CameraParams p;
    if (!view->gray || v->count("--width") > 0) p.width = view->width;
    if (!view->gray || v->count("--height") > 0) p.height = view->height;
    const render::Camera cam(render::demo_scene(), p, render::parse_condition(view->condition), view->seed);
    const render::Pose pose = render::demo_pose();
    const cv::Mat img = view->gray ? cam.render_gray(pose.position_m, pose.attitude, view->t_s)
                                   : cam.render_color(pose.position_m, pose.attitude, view->t_s);
    if (!cv::imwrite(view->out, img)) throw render::RenderError("cannot write '" + view->out + "'");
    std::printf("wrote %s (%dx%d %s)\n", view->out.c_str(), img.cols, img.rows, view->gray ? "gray" : "colour");
  });
}

const cfn::cli::Registrar kRegistrar{&register_render_commands};

}  // namespace

#endif
