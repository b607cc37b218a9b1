// Perturbed camera views: the displaced pose, the waypoints recomputed for it (a view displaced
// left sees the track to its right by the same amount), the rendered frame, the seeded offsets,
// and the recorder adding the views beside each kept frame.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "host_sim/eval/dataset_recorder.hpp"
#include "host_sim/eval/perturbed_view.hpp"
#include "host_sim/learn/perception_architectures.hpp"
#include "host_sim/world/gate.hpp"
#include "host_sim/world/waypoints.hpp"

namespace {

using namespace cfn;

const char* kTrack = CFN_SOURCE_DIR "/host_sim/tracks/test/test-01-oval.json";

struct Fixture {
  eval::TrackViews views{kTrack, "grass", 1};
  double s = 3.0;
  Eigen::Vector3d position;
  Eigen::Quaterniond attitude;
  Fixture() {
    position = views.centerline().position(s);
    attitude = Eigen::Quaterniond(
        Eigen::AngleAxisd(world::heading_yaw_rad(views.centerline().tangent(s)), Eigen::Vector3d::UnitZ()));
  }
  eval::PerturbedView view(const eval::ViewOffset& o) const {
    return eval::render_perturbed_view(views.camera(), views.centerline(), s, position, attitude, 0.5, o);
  }
  // A camera tick at t = 0.5 s with attitude `att`: `frame` becomes the flight camera's frame,
  // which the sample points to; the labels are the ground truth there.
  eval::CameraSample sample(const Eigen::Quaterniond& att, std::vector<uint8_t>& frame) const {
    const cv::Mat gray = views.camera().render_gray(position, att, 0.5);
    frame.assign(gray.datastart, gray.dataend);
    eval::CameraSample c;
    c.frame = &frame;
    c.frame_time_us = 500000;
    c.position_m = position;
    c.attitude = att;
    c.progress_s = s;
    c.waypoints_body = world::ground_truth_waypoints(views.centerline(), s, position, att);
    return c;
  }
};

TEST(PerturbedView, ALeftDisplacedViewSeesTheWaypointsToItsRightByTheOffset) {
  const Fixture f;
  const eval::PerturbedView base = f.view({});
  const eval::PerturbedView left = f.view({1.2, 0.0, 0.0});
  for (std::size_t i = 0; i < base.waypoints_body.size(); ++i) {
    EXPECT_NEAR(left.waypoints_body[i].y(), base.waypoints_body[i].y() - 1.2, 1e-9) << "waypoint " << i;
    EXPECT_NEAR(left.waypoints_body[i].x(), base.waypoints_body[i].x(), 1e-9);
    EXPECT_NEAR(left.waypoints_body[i].z(), base.waypoints_body[i].z(), 1e-9);
  }
  const eval::PerturbedView up = f.view({0.0, 0.5, 0.0});
  for (std::size_t i = 0; i < base.waypoints_body.size(); ++i)
    EXPECT_NEAR(up.waypoints_body[i].z(), base.waypoints_body[i].z() - 0.5, 1e-9) << "higher camera: track lower";
}

TEST(PerturbedView, AYawedViewSeesTheWaypointsRotatedTheOtherWay) {
  const Fixture f;
  const double yaw = 15.0 * M_PI / 180.0;
  const eval::PerturbedView base = f.view({});
  const eval::PerturbedView turned = f.view({0.0, 0.0, yaw});
  const Eigen::Matrix3d back = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (std::size_t i = 0; i < base.waypoints_body.size(); ++i)
    EXPECT_LT((turned.waypoints_body[i] - back * base.waypoints_body[i]).norm(), 1e-9) << "waypoint " << i;
  EXPECT_LT(turned.waypoints_body[0].y(), base.waypoints_body[0].y()) << "nose left: the track moves right";
}

TEST(PerturbedView, TheFrameIsTheCameraAtTheDisplacedPoseAndTheZeroOffsetIsTheOriginalView) {
  const Fixture f;
  const cv::Mat gray = f.views.camera().render_gray(f.position, f.attitude, 0.5);
  EXPECT_EQ(f.view({}).frame, std::vector<uint8_t>(gray.datastart, gray.dataend));
  const eval::ViewOffset o{-0.8, 0.3, 0.1};
  const eval::DisplacedPose p = eval::displace(f.position, f.attitude, o);
  const cv::Mat moved = f.views.camera().render_gray(p.position_m, p.attitude, 0.5);
  EXPECT_EQ(f.view(o).frame, std::vector<uint8_t>(moved.datastart, moved.dataend));
  EXPECT_NE(f.view(o).frame, f.view({}).frame);
  EXPECT_GE(eval::displace(f.position, f.attitude, {0.0, -50.0, 0.0}).position_m.z(), eval::kMinViewHeight_m);
}

// `cfn dataset --camera-supersample`: the views are drawn at the race camera's supersampling.
TEST(PerturbedView, TheViewsCameraDrawsAtTheSupersamplingAsked) {
  const Fixture f;
  const eval::TrackViews coarse(kTrack, "grass", 1, render::kShippedPerceptionInput, render::kShippedCameraUptiltDeg, 2);
  EXPECT_EQ(f.views.camera().params().supersample, render::kShippedSupersample);
  EXPECT_EQ(coarse.camera().params().supersample, 2);
  const cv::Mat fine = f.views.camera().render_gray(f.position, f.attitude, 0.5);
  const cv::Mat two = coarse.camera().render_gray(f.position, f.attitude, 0.5);
  EXPECT_NE(std::vector<uint8_t>(fine.datastart, fine.dataend), std::vector<uint8_t>(two.datastart, two.dataend));
}

TEST(PerturbedView, OffsetsAreSeededAndStayInTheirRanges) {
  const eval::ViewRanges r{1.5, 0.75, 20.0};
  double max_lat = 0.0;
  for (uint64_t k = 0; k < 200; ++k) {
    const eval::ViewOffset o = eval::draw_offset(r, 7, k);
    EXPECT_LE(std::abs(o.lateral_m), 1.5);
    EXPECT_LE(std::abs(o.height_m), 0.75);
    EXPECT_LE(std::abs(o.yaw_rad), 20.0 * M_PI / 180.0 + 1e-12);
    max_lat = std::max(max_lat, std::abs(o.lateral_m));
    EXPECT_EQ(o.lateral_m, eval::draw_offset(r, 7, k).lateral_m);
  }
  EXPECT_GT(max_lat, 1.2) << "the range is used";
  EXPECT_NE(eval::draw_offset(r, 7, 0).lateral_m, eval::draw_offset(r, 8, 0).lateral_m);
}

TEST(PerturbedView, TheRecorderAddsTheViewsBesideEachKeptFrameWithTheirOwnLabels) {
  const Fixture f;
  eval::RecorderOptions o;
  o.perturbed_views = 2;
  eval::DatasetRecorder rec(o);
  const cv::Mat gray = f.views.camera().render_gray(f.position, f.attitude, 0.5);
  const std::vector<uint8_t> frame(gray.datastart, gray.dataend);
  eval::CameraSample s;
  s.frame = &frame;
  s.frame_time_us = 500000;
  s.position_m = f.position;
  s.attitude = f.attitude;
  s.progress_s = f.s;
  s.waypoints_body = f.view({}).waypoints_body;
  EXPECT_THROW(rec.add(s), eval::RecorderError) << "no track views given";
  eval::DatasetRecorder rec2(o);
  rec2.begin_run(&f.views);
  rec2.add(s);
  ASSERT_EQ(rec2.perception().size(), 3u);
  for (std::size_t k = 0; k < 2; ++k) {
    const eval::PerturbedView v = f.view(eval::draw_offset(o.view_ranges, o.view_seed, k));
    EXPECT_EQ(std::vector<uint8_t>(rec2.perception().input_bytes(k + 1), rec2.perception().input_bytes(k + 1) + 3072),
              v.frame);
    EXPECT_FLOAT_EQ(rec2.perception().target_row(k + 1)[1], static_cast<float>(v.waypoints_body[0].y()));
  }
}

TEST(PerturbedView, WithTheAttitudeInputEverySampleIsItsFrameThenTheAttitudesBytes) {
  const Fixture f;
  eval::RecorderOptions o;
  o.perturbed_views = 2;
  o.attitude_input = true;
  eval::DatasetRecorder rec(o);
  rec.begin_run(&f.views);
  // Pitched 20 degrees nose down and rolled 10: bytes that a level vehicle's are not.
  const Eigen::Quaterniond att = f.attitude * Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitX());
  std::vector<uint8_t> frame;
  rec.add(f.sample(att, frame));
  ASSERT_EQ(rec.perception().size(), 3u);
  ASSERT_EQ(rec.perception().input_size(), 3072 + learn::kAttitudeInputs);
  const std::array<uint8_t, learn::kAttitudeInputs> want = learn::attitude_bytes(att);
  ASSERT_NE(want, learn::attitude_bytes(Eigen::Quaterniond::Identity()));
  for (std::size_t k = 0; k < 3; ++k) {
    const uint8_t* in = rec.perception().input_bytes(k);
    const std::vector<uint8_t> view =
        k == 0 ? frame
               : eval::render_perturbed_view(f.views.camera(), f.views.centerline(), f.s, f.position, att, 0.5,
                                             eval::draw_offset(o.view_ranges, o.view_seed, k - 1))
                     .frame;
    EXPECT_EQ(std::vector<uint8_t>(in, in + 3072), view) << "sample " << k;
    EXPECT_EQ(std::vector<uint8_t>(in + 3072, in + 3075), std::vector<uint8_t>(want.begin(), want.end())) << "sample " << k;
  }
}

// RecorderOptions::rerender_frames with views of a camera tilted further up than the flight's:
// every stored sample, the kept frame and its views, is the tilted camera's, at the flight's
// pose, with the flight's labels; with views of the flight's own camera it is the flight's frame.
TEST(PerturbedView, RenderedAgainTheKeptFrameIsTheViewsCamerasAtTheFlightsPose) {
  const Fixture f;  // the flight's camera: the shipped 25 degrees
  const eval::TrackViews tilted{kTrack, "grass", 1, render::kShippedPerceptionInput, 40.0};
  ASSERT_EQ(tilted.camera().params().uptilt_deg, 40.0);
  const Eigen::Quaterniond att = f.attitude * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY());  // nose down
  std::vector<uint8_t> frame;
  const eval::CameraSample s = f.sample(att, frame);
  eval::RecorderOptions o;
  o.perturbed_views = 1;
  o.rerender_frames = true;
  auto record = [&](const eval::TrackViews& views) {
    eval::DatasetRecorder rec(o);
    rec.begin_run(&views);
    rec.add(s);
    return rec.perception();
  };
  const learn::Dataset d = record(tilted);
  ASSERT_EQ(d.size(), 2u);
  const cv::Mat want = tilted.camera().render_gray(f.position, att, 0.5);
  EXPECT_EQ(std::vector<uint8_t>(d.input_bytes(0), d.input_bytes(0) + 3072), std::vector<uint8_t>(want.datastart, want.dataend));
  EXPECT_NE(std::vector<uint8_t>(d.input_bytes(0), d.input_bytes(0) + 3072), frame) << "the flight's own frame was stored";
  const std::vector<float> labels = eval::DatasetRecorder::waypoint_values(s);
  EXPECT_EQ(std::vector<float>(d.target_row(0), d.target_row(0) + 15), labels);
  const eval::PerturbedView v = eval::render_perturbed_view(tilted.camera(), tilted.centerline(), f.s, f.position, att, 0.5,
                                                            eval::draw_offset(o.view_ranges, o.view_seed, 0));
  EXPECT_EQ(std::vector<uint8_t>(d.input_bytes(1), d.input_bytes(1) + 3072), v.frame) << "the view is the tilted camera's";
  // Views of the flight's own camera: the flight's frame, byte for byte.
  const learn::Dataset same = record(f.views);
  EXPECT_EQ(std::vector<uint8_t>(same.input_bytes(0), same.input_bytes(0) + 3072), frame);
  // Without views there is no camera to render with.
  eval::DatasetRecorder none(o);
  EXPECT_THROW(none.add(s), eval::RecorderError);
}

}  // namespace
