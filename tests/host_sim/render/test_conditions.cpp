// The eight environment conditions: names, visible differences, determinism.
#include "host_sim/render/camera.hpp"
#include "host_sim/render/contact_sheet.hpp"
#include "host_sim/render/environment.hpp"

#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <vector>

namespace {

using cfn::render::Camera;
using cfn::render::CameraParams;
using cfn::render::Condition;
using cfn::render::condition_name;
using cfn::render::kAllConditions;
using cfn::render::parse_condition;
using cfn::render::RenderError;

bool identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

double mean_abs_difference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Scalar m = cv::mean(d);
  return (m[0] + m[1] + m[2]) / a.channels();
}

TEST(RenderConditions, NamesRoundTrip) {
  for (Condition c : kAllConditions) EXPECT_EQ(parse_condition(condition_name(c)), c);
  EXPECT_EQ(condition_name(Condition::grass_hd), "grass-hd");
  EXPECT_EQ(parse_condition("night"), Condition::night);
}

TEST(RenderConditions, UnknownNameIsAnErrorListingTheValidNames) {
  try {
    parse_condition("lava");
    FAIL() << "parse_condition accepted 'lava'";
  } catch (const RenderError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'lava'"), std::string::npos) << m;
    for (Condition c : kAllConditions) EXPECT_NE(m.find(std::string(condition_name(c))), std::string::npos) << m;
  }
  EXPECT_THROW(parse_condition(""), RenderError);
  EXPECT_THROW(parse_condition("Grass"), RenderError);  // names are case-sensitive
  EXPECT_THROW(parse_condition("grass_hd"), RenderError);
}

// Every pair of conditions must look different, both in colour and in the network's gray view.
TEST(RenderConditions, EveryPairOfConditionsDiffersVisibly) {
  const auto scene = cfn::render::demo_scene();
  const auto pose = cfn::render::demo_pose();
  CameraParams colour_params;
  colour_params.width = 160;
  colour_params.height = 120;
  std::vector<cv::Mat> colour, gray;
  for (Condition c : kAllConditions) {
    colour.push_back(Camera(scene, colour_params, c, 1).render_color(pose.position_m, pose.attitude, 0.0));
    gray.push_back(Camera(scene, CameraParams{}, c, 1).render_gray(pose.position_m, pose.attitude, 0.0));
  }
  // Measured closest pair (grass vs grass-hd): 14.2 colour, 10.0 gray.
  constexpr double kMinColourDifference = 8.0;  // mean |difference| per channel, 0..255
  constexpr double kMinGrayDifference = 5.0;
  for (std::size_t i = 0; i < kAllConditions.size(); ++i) {
    for (std::size_t j = i + 1; j < kAllConditions.size(); ++j) {
      EXPECT_GT(mean_abs_difference(colour[i], colour[j]), kMinColourDifference)
          << condition_name(kAllConditions[i]) << " vs " << condition_name(kAllConditions[j]);
      EXPECT_GT(mean_abs_difference(gray[i], gray[j]), kMinGrayDifference)
          << condition_name(kAllConditions[i]) << " vs " << condition_name(kAllConditions[j]);
    }
  }
}

TEST(RenderConditions, NightIsDarkButItsGatesAreLit) {
  const auto scene = cfn::render::demo_scene();
  const auto pose = cfn::render::demo_pose();
  const Camera night(scene, CameraParams{}, Condition::night, 1);
  const Camera day(scene, CameraParams{}, Condition::grass, 1);
  const cv::Mat n = night.render_gray(pose.position_m, pose.attitude, 0.0);
  const cv::Mat d = day.render_gray(pose.position_m, pose.attitude, 0.0);
  EXPECT_LT(cv::mean(n)[0], 0.5 * cv::mean(d)[0]);
  // The first gate's top bar, where it is nearest: brighter than most of the night image.
  const auto& g = scene.gates[0];
  const auto uv = night.project(g.center + g.up * (0.5 * g.height_m + 0.5 * g.frame_thickness_m), pose.position_m, pose.attitude);
  ASSERT_TRUE(uv.has_value());
  const int bar = n.at<std::uint8_t>(static_cast<int>(std::lround(uv->y())), static_cast<int>(std::lround(uv->x())));
  EXPECT_GT(bar, 3.0 * cv::mean(n)[0]);
}

TEST(RenderConditions, SameInputsGiveIdenticalBytes) {
  const auto scene = cfn::render::demo_scene();
  const auto pose = cfn::render::demo_pose();
  for (Condition c : kAllConditions) {
    const Camera a(scene, CameraParams{}, c, 7), b(scene, CameraParams{}, c, 7);
    EXPECT_TRUE(identical(a.render_gray(pose.position_m, pose.attitude, 1.25), b.render_gray(pose.position_m, pose.attitude, 1.25)))
        << condition_name(c);
    EXPECT_TRUE(identical(a.render_gray(pose.position_m, pose.attitude, 1.25), a.render_gray(pose.position_m, pose.attitude, 1.25)))
        << condition_name(c);
  }
}

// make_ground_texture keeps its working images per thread (condition.cpp, Workspace): each
// texture, built after every other condition and seed in this thread, has the bytes it has
// when it is the first a new thread builds.
TEST(RenderConditions, AGroundTextureDoesNotDependOnTheTexturesBuiltBeforeIt) {
  const auto scene = cfn::render::demo_scene();
  std::vector<cv::Mat> first;
  for (Condition c : kAllConditions) {
    std::thread fresh([&] { first.push_back(cfn::render::detail::make_ground_texture(c, scene, 5).bgr); });
    fresh.join();
  }
  for (int round = 0; round < 2; ++round) {
    std::size_t i = 0;
    for (Condition c : kAllConditions) {
      cfn::render::detail::make_ground_texture(c, scene, 6 + round);  // leaves other values behind
      EXPECT_TRUE(identical(cfn::render::detail::make_ground_texture(c, scene, 5).bgr, first[i++])) << condition_name(c);
    }
  }
}

TEST(RenderConditions, SeedChangesTheTextureAndRainFollowsTheCameraFrame) {
  const auto scene = cfn::render::demo_scene();
  const auto pose = cfn::render::demo_pose();
  CameraParams p;
  p.width = 160;
  p.height = 120;
  const Camera seed1(scene, p, Condition::grass_hd, 1), seed2(scene, p, Condition::grass_hd, 2);
  EXPECT_FALSE(identical(seed1.render_color(pose.position_m, pose.attitude, 0.0), seed2.render_color(pose.position_m, pose.attitude, 0.0)));
  // Rain: a new set of streaks each 1/60 s frame, the same within a frame.
  const Camera rain(scene, p, Condition::rain, 3);
  const cv::Mat f0 = rain.render_color(pose.position_m, pose.attitude, 0.0);
  EXPECT_TRUE(identical(f0, rain.render_color(pose.position_m, pose.attitude, 0.5 / 60.0)));
  EXPECT_FALSE(identical(f0, rain.render_color(pose.position_m, pose.attitude, 1.0 / 60.0)));
  // Without rain, time does not matter.
  const Camera grass(scene, p, Condition::grass, 3);
  EXPECT_TRUE(identical(grass.render_color(pose.position_m, pose.attitude, 0.0), grass.render_color(pose.position_m, pose.attitude, 3.0)));
}

TEST(RenderConditions, ContactSheetHasATilePerCondition) {
  cfn::render::ContactSheetOptions o;
  o.tile_width = 80;
  o.tile_height = 60;
  o.gray_scale = 1;
  o.columns = 4;
  const cv::Mat sheet = cfn::render::make_contact_sheet(cfn::render::demo_scene(), cfn::render::demo_pose(), o);
  EXPECT_EQ(sheet.type(), CV_8UC3);
  // 4 columns of (80 + gap + 64), 2 rows of (label + 60).
  EXPECT_EQ(sheet.cols, 8 + 4 * (80 + 8 + 64 + 8));
  EXPECT_EQ(sheet.rows, 8 + 2 * (26 + 60 + 8));
  EXPECT_THROW(cfn::render::write_contact_sheet("/nonexistent-dir/x.png", cfn::render::demo_scene(), cfn::render::demo_pose(), o),
               RenderError);
}

}  // namespace
