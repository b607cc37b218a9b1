// DatasetRecorder: the sample layouts of the perception and CFN datasets, the on-track
// filter (the paper's temporary buffers), the frame stride, on-track-only frames, the calibration files that
// `cfn export` reads, and the camera-tick hook of run_race.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/dataset_recorder.hpp"
#include "host_sim/eval/perturbed_view.hpp"
#include "host_sim/eval/race.hpp"
#include "tools/export/exporter.hpp"
#include "tests/support/scratch.hpp"

namespace {

namespace fs = std::filesystem;
using cfn::eval::CameraSample;
using cfn::eval::DatasetRecorder;

constexpr uint64_t kTickUs = 1000000 / 60;

CameraSample sample(uint64_t tick, bool on_track, const std::vector<uint8_t>* frame = nullptr) {
  CameraSample s;
  s.time_us = tick * kTickUs;
  s.frame = frame;
  for (int w = 0; w < 5; ++w) s.waypoints_body[static_cast<std::size_t>(w)] = Eigen::Vector3d(w + 1.0, -0.5 * w, 0.25 * w);
  s.roll_rad = 0.1;
  s.pitch_rad = -0.2;
  s.velocity_body_m_s = Eigen::Vector3d(3.0, 0.5, -0.25);
  s.sticks = {0.6, -0.1, 0.2, 0.05};
  s.on_track = on_track;
  return s;
}

TEST(DatasetRecorder, PerceptionSampleIsTheUint8FrameStandingForPixelOver255AndTheFifteenWaypointValues) {
  std::vector<uint8_t> frame(3072);
  for (std::size_t i = 0; i < frame.size(); ++i) frame[i] = static_cast<uint8_t>(i % 256);
  DatasetRecorder rec;
  rec.add(sample(0, true, &frame));
  ASSERT_EQ(rec.perception().size(), 1u);
  ASSERT_EQ(rec.perception().input_size(), 3072);
  ASSERT_EQ(rec.perception().target_size(), 15);
  ASSERT_EQ(rec.perception().input_encoding(), cfn::learn::InputEncoding::Unit8);
  EXPECT_EQ(std::vector<uint8_t>(rec.perception().input_bytes(0), rec.perception().input_bytes(0) + 3072), frame);
  const Eigen::MatrixXf in = rec.perception().gather_inputs({0});
  EXPECT_FLOAT_EQ(in(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(in(0, 255), 1.0f);
  EXPECT_FLOAT_EQ(in(0, 1000), static_cast<float>(1000 % 256) / 255.0f);
  const float* t = rec.perception().target_row(0);
  EXPECT_FLOAT_EQ(t[0], 1.0f);   // waypoint 0 x
  EXPECT_FLOAT_EQ(t[4], -0.5f);  // waypoint 1 y
  EXPECT_FLOAT_EQ(t[14], 1.0f);  // waypoint 4 z
}

TEST(DatasetRecorder, CfnSampleIsWaypointsThenRollPitchVelocityToTaer) {
  DatasetRecorder rec;
  rec.add(sample(0, true));
  EXPECT_EQ(rec.perception().size(), 0u) << "no frame, no perception sample";
  ASSERT_EQ(rec.cfn().size(), 1u);
  ASSERT_EQ(rec.cfn().input_size(), 20);
  const float* in = rec.cfn().input_row(0);
  EXPECT_FLOAT_EQ(in[3], 2.0f);  // waypoint 1 x
  EXPECT_FLOAT_EQ(in[15], 0.1f);
  EXPECT_FLOAT_EQ(in[16], -0.2f);
  EXPECT_FLOAT_EQ(in[17], 3.0f);
  EXPECT_FLOAT_EQ(in[18], 0.5f);
  EXPECT_FLOAT_EQ(in[19], -0.25f);
  const float* out = rec.cfn().target_row(0);
  EXPECT_FLOAT_EQ(out[0], 0.6f);
  EXPECT_FLOAT_EQ(out[1], -0.1f);
  EXPECT_FLOAT_EQ(out[2], 0.2f);
  EXPECT_FLOAT_EQ(out[3], 0.05f);
}

TEST(DatasetRecorder, OnTrackFilterKeepsOnlyStretchesAtLeastTheGivenLength) {
  DatasetRecorder rec({1.0, 1});
  uint64_t k = 0;
  for (int i = 0; i < 30; ++i) rec.add(sample(k++, true));   // 0.48 s on track: dropped
  rec.add(sample(k++, false));
  for (int i = 0; i < 90; ++i) rec.add(sample(k++, true));   // 1.48 s: kept
  rec.add(sample(k++, false));
  for (int i = 0; i < 62; ++i) rec.add(sample(k++, true));   // 61 ticks = 1.017 s, kept at the run end
  EXPECT_EQ(rec.cfn().size(), 90u) << "the open stretch is only judged at end_run";
  rec.end_run();
  EXPECT_EQ(rec.cfn().size(), 152u);
  EXPECT_EQ(rec.dropped_cfn_samples(), 30u);
  // Length is first to last sample: 61 samples span 60 ticks = 0.99996 s, just short.
  rec.add(sample(k++, false));
  for (int i = 0; i < 61; ++i) rec.add(sample(k++, true));
  rec.end_run();
  EXPECT_EQ(rec.cfn().size(), 152u);
  EXPECT_EQ(rec.dropped_cfn_samples(), 91u);
}

TEST(DatasetRecorder, WithoutFilterOffTrackSamplesAreKept) {
  DatasetRecorder rec;
  rec.add(sample(0, false));
  rec.add(sample(1, true));
  EXPECT_EQ(rec.cfn().size(), 2u);
}

TEST(DatasetRecorder, FrameStrideKeepsEveryNthFrame) {
  std::vector<uint8_t> frame(3072, 7);
  DatasetRecorder rec({0.0, 3});
  for (uint64_t k = 0; k < 10; ++k) rec.add(sample(k, true, &frame));
  EXPECT_EQ(rec.perception().size(), 4u);  // frames 0, 3, 6, 9
  EXPECT_EQ(rec.cfn().size(), 10u);
}

TEST(DatasetRecorder, FramesOnTrackOnlyDropsOffTrackFramesAndStridesOverTheKeptOnes) {
  std::vector<uint8_t> frame(3072, 7);
  cfn::eval::RecorderOptions o;
  o.frame_stride = 2;
  o.frames_on_track_only = true;
  DatasetRecorder rec(o);
  // On, off, off, on, on, off, on: the four on-track frames, of which every second is kept.
  const bool on[] = {true, false, false, true, true, false, true};
  for (uint64_t k = 0; k < 7; ++k) rec.add(sample(k, on[k], &frame));
  EXPECT_EQ(rec.perception().size(), 2u);
  EXPECT_EQ(rec.cfn().size(), 7u);  // the CFN set has its own filter (filter_on_track_s)
  o.frames_on_track_only = false;
  DatasetRecorder all(o);
  for (uint64_t k = 0; k < 7; ++k) all.add(sample(k, on[k], &frame));
  EXPECT_EQ(all.perception().size(), 4u);  // frames 0, 2, 4, 6
}

TEST(DatasetRecorder, FramesAfterResetKeepsOnlyTheFramesTakenSoonAfterAReset) {
  std::vector<uint8_t> frame(3072, 7);
  cfn::eval::RecorderOptions o;
  o.frames_after_reset_s = 2.5 * kTickUs * 1e-6;  // two and a half camera ticks
  DatasetRecorder rec(o);
  // No reset before tick 3, a reset at tick 3, another at tick 8: kept are ticks 3, 4, 5 (0, 1
  // and 2 ticks after the first reset) and 8, 9 (after the second).
  for (uint64_t k = 0; k < 10; ++k) {
    std::vector<uint8_t> tagged(frame);
    tagged[0] = static_cast<uint8_t>(k);
    CameraSample s = sample(k, true, &tagged);
    s.frame_time_us = s.time_us;
    if (k >= 3) s.last_reset_us = (k < 8 ? 3 : 8) * kTickUs;
    rec.add(s);
  }
  ASSERT_EQ(rec.perception().size(), 5u);
  const uint8_t kept[] = {3, 4, 5, 8, 9};
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(rec.perception().input_bytes(i)[0], kept[i]) << "sample " << i;
  EXPECT_EQ(rec.cfn().size(), 10u);  // the CFN set is not filtered by it
  o.frames_after_reset_s = -1.0;
  EXPECT_THROW(DatasetRecorder{o}, cfn::eval::RecorderError);
}

TEST(DatasetRecorder, RejectsAFrameOfTheWrongSizeAndBadOptions) {
  std::vector<uint8_t> frame(3000);
  DatasetRecorder rec;
  try {
    rec.add(sample(0, true, &frame));
    FAIL() << "no error for a 3000-byte frame";
  } catch (const cfn::eval::RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find("'frame' has 3000 bytes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(DatasetRecorder({-1.0, 1}), cfn::eval::RecorderError);
  EXPECT_THROW(DatasetRecorder({0.0, 0}), cfn::eval::RecorderError);
}

TEST(DatasetRecorder, CalibrationFilesAreReadByTheExporter) {
  const fs::path dir = cfn::test_support::fresh_scratch_dir("recorder_test");
  DatasetRecorder rec;
  for (uint64_t k = 0; k < 10; ++k) {
    std::vector<uint8_t> frame(3072, static_cast<uint8_t>(10 * k));
    rec.add(sample(k, true, &frame));
  }
  cfn::eval::write_calibration_frames(rec.perception(), 5, dir / "calib.frames");
  const auto frames = cfn::exporter::load_calibration(cfn::exporter::NetId::Perception, (dir / "calib.frames").string());
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_FLOAT_EQ(frames[1][0], 20.0f / 255.0f) << "evenly spread: frames 0, 2, 4, 6, 8";
  cfn::eval::write_calibration_inputs(rec.cfn(), 100, dir / "calib.txt");
  const auto inputs = cfn::exporter::load_calibration(cfn::exporter::NetId::Cfn, (dir / "calib.txt").string());
  ASSERT_EQ(inputs.size(), 10u);
  ASSERT_EQ(inputs[0].size(), 20u);
  EXPECT_FLOAT_EQ(inputs[0][16], -0.2f);
  EXPECT_THROW(cfn::eval::write_calibration_frames(DatasetRecorder().perception(), 5, dir / "none.frames"),
               cfn::eval::RecorderError);
  fs::remove_all(dir);
}

TEST(RollPitch, FollowTheFluZyxSigns) {
  const double a = 0.3;
  const auto roll = cfn::eval::roll_pitch_rad(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX())));
  EXPECT_NEAR(roll[0], a, 1e-12);  // about +x: left side up
  EXPECT_NEAR(roll[1], 0.0, 1e-12);
  const auto pitch = cfn::eval::roll_pitch_rad(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY())));
  EXPECT_NEAR(pitch[0], 0.0, 1e-12);
  EXPECT_NEAR(pitch[1], a, 1e-12);  // about +y (left): nose down
  // Yaw does not leak into roll / pitch.
  const Eigen::Quaterniond q = Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX());
  const auto rp = cfn::eval::roll_pitch_rad(q);
  EXPECT_NEAR(rp[0], 0.4, 1e-12);
  EXPECT_NEAR(rp[1], -0.2, 1e-12);
}

TEST(RaceHook, CameraTicksArriveAtSixtyHertzWithFramesAndTheTimeLimitEndsTheRace) {
  const fs::path dir = cfn::test_support::scratch_path("race_hook_test");
  cfn::eval::RaceOptions o;
  o.track_file = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/train/train-01-rounded-rectangle.json";
  o.camera = true;
  o.out_dir = dir;
  o.time_limit_s = 1.0;
  o.time_limit_ends_race = true;
  o.show_progress = false;
  std::vector<CameraSample> got;
  std::size_t frames = 0, bad_frames = 0;
  o.on_camera_frame = [&](const CameraSample& s) {
    got.push_back(s);
    if (s.frame) ++frames;
    if (s.frame && s.frame->size() != 3072) ++bad_frames;
  };
  fs::create_directories(dir);
  cfn::bridge::InProcessLink link;
  const auto r = cfn::eval::run_race(o, link);
  EXPECT_FALSE(r.finished);
  EXPECT_EQ(got.size(), 60u);
  EXPECT_EQ(frames, got.size());
  EXPECT_EQ(bad_frames, 0u);
  ASSERT_GE(got.size(), 2u);
  EXPECT_GT(got[0].waypoints_body[0].x(), 0.0) << "the first waypoint lies ahead (body +x)";
  EXPECT_GT(got.back().sticks[0], 0.0) << "the PID pilot commands thrust";
  EXPECT_TRUE(got.back().on_track);
  fs::remove_all(dir);
}

// RaceOptions::camera_uptilt_deg: the race's camera is tilted as asked. Every frame is what a
// camera at that tilt sees at the tick's pose (the track views' camera of the same track,
// condition and seed), and not what the shipped 25-degree camera sees there.
TEST(RaceHook, TheRacesCameraIsTiltedByCameraUptilt) {
  const fs::path dir = cfn::test_support::scratch_path("race_tilt_test");
  cfn::eval::RaceOptions o;
  o.track_file = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/train/train-01-rounded-rectangle.json";
  o.camera = true;
  o.camera_uptilt_deg = 40.0;
  o.out_dir = dir;
  o.time_limit_s = 0.25;
  o.time_limit_ends_race = true;
  o.show_progress = false;
  const cfn::eval::TrackViews tilted(o.track_file, o.condition, o.seed, o.camera_input, 40.0);
  const cfn::eval::TrackViews shipped(o.track_file, o.condition, o.seed, o.camera_input);
  std::size_t frames = 0, tilted_frames = 0, shipped_frames = 0;
  o.on_camera_frame = [&](const CameraSample& s) {
    if (!s.frame) return;
    ++frames;
    const double t = static_cast<double>(s.frame_time_us) * 1e-6;
    const cv::Mat a = tilted.camera().render_gray(s.position_m, s.attitude, t);
    const cv::Mat b = shipped.camera().render_gray(s.position_m, s.attitude, t);
    tilted_frames += *s.frame == std::vector<uint8_t>(a.datastart, a.dataend) ? 1 : 0;
    shipped_frames += *s.frame == std::vector<uint8_t>(b.datastart, b.dataend) ? 1 : 0;
  };
  fs::create_directories(dir);
  cfn::bridge::InProcessLink link;
  cfn::eval::run_race(o, link);
  EXPECT_EQ(frames, 15u);
  EXPECT_EQ(tilted_frames, frames);
  EXPECT_EQ(shipped_frames, 0u);
  fs::remove_all(dir);
}

}  // namespace
