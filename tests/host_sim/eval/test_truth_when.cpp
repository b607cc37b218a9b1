// RaceOptions::truth_frames, a perception flight's diagnostic: the frames it names are flown on
// ground-truth waypoints (the request's waypoint source switches), the others on the network's,
// and the episode counts them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/episode.hpp"
#include "host_sim/render/camera.hpp"

namespace fs = std::filesystem;
using cfn::eval::RaceOptions;
using TruthWhen = cfn::eval::TruthFrames::When;

namespace {

// Per camera frame sent: its waypoint source, and whether a true waypoint was outside the image.
class SourceProbe : public cfn::eval::EpisodeObserver {
 public:
  void on_exchange(const cfn::eval::Episode&, const cfn::bridge::FcRequest& req, const cfn::bridge::FcResponse&) override {
    if (!req.camera_frame) return;
    ++frames;
    const bool truth = req.waypoint_source == cfn::proto::WaypointSource::GroundTruth;
    truth_frames += truth ? 1 : 0;
    bool out = false;
    for (std::size_t i = 0; i < req.waypoints_body->size(); ++i) {  // no noise: the ground truth
      if (only_waypoint != 0 && i + 1 != static_cast<std::size_t>(only_waypoint)) continue;
      const auto pixel = cfn::render::project_body_point({}, (*req.waypoints_body)[i]);
      out = out || !cfn::render::in_image(cfn::render::CameraParams{}, pixel);
    }
    out_of_view += out ? 1 : 0;
    mismatched_out_of_view += out != truth ? 1 : 0;
    if (!resets_us.empty()) {  // the frame's age since the last reset, against after_reset_s
      const double age_s = (req.time_us - resets_us.back()) * 1e-6;
      // A frame is taken at a 1 ms physics step and sent at the next 2 ms firmware step: within
      // 2 ms of the limit its age here does not decide.
      if (std::abs(age_s - after_reset_s) > 0.002) mismatched_after_reset += (age_s < after_reset_s) != truth ? 1 : 0;
      after_reset_truth += truth && age_s < after_reset_s + 0.002 ? 1 : 0;
    } else {
      truth_before_any_reset += truth ? 1 : 0;
    }
  }
  void on_step(const cfn::eval::Episode& ep, const cfn::eval::StepEvents& ev) override {
    if (ev.referee.kind == cfn::world::Referee::Event::GateMissed) resets_us.push_back(ep.time_us());
  }
  int only_waypoint = 0;       // as TruthFrames::waypoint
  double after_reset_s = 0.0;  // as TruthFrames::seconds
  int frames = 0, truth_frames = 0, out_of_view = 0, mismatched_out_of_view = 0;
  int mismatched_after_reset = 0, after_reset_truth = 0, truth_before_any_reset = 0;
  std::vector<uint64_t> resets_us;
};

struct Flight {
  SourceProbe probe;
  uint64_t counted_truth = 0, counted_frames = 0;
};

Flight fly(TruthWhen when, double share, double seconds, int waypoint = 0, double after_reset_s = 0.0) {
  const char* track = "train-04-hairpin.json";
  RaceOptions o;
  o.pilot = "pid2";
  o.perception = true;
  o.truth_frames = {when, share, waypoint, after_reset_s};
  const auto t = cfn::world::load_track(fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/train" / track);
  cfn::bridge::InProcessLink link;
  cfn::eval::Episode ep(link);
  Flight f;
  f.probe.only_waypoint = waypoint;
  f.probe.after_reset_s = after_reset_s;
  ep.add_observer(f.probe);
  ep.reset(t, o);
  while (ep.time_us() < static_cast<uint64_t>(seconds * 1e6) && !ep.finished()) ep.step();
  f.counted_truth = ep.truth_frames();
  f.counted_frames = ep.camera_frames();
  return f;
}

}  // namespace

TEST(TruthWhen, NeverFliesEveryFrameOnTheNetwork) {
  const Flight f = fly(TruthWhen::Never, 0.0, 1.0);
  EXPECT_GT(f.probe.frames, 50);
  EXPECT_EQ(f.probe.truth_frames, 0);
  EXPECT_EQ(f.counted_truth, 0u);
}

TEST(TruthWhen, OutOfViewFliesExactlyTheFramesWithATrueWaypointOutsideTheImageOnGroundTruth) {
  const Flight f = fly(TruthWhen::OutOfView, 0.0, 8.0);
  ASSERT_GT(f.probe.out_of_view, 0) << "PID2 on the hairpin must lose a waypoint from view in 8 s";
  EXPECT_LT(f.probe.out_of_view, f.probe.frames);
  EXPECT_EQ(f.probe.mismatched_out_of_view, 0);
  EXPECT_EQ(f.counted_truth, static_cast<uint64_t>(f.probe.truth_frames));
  EXPECT_EQ(f.counted_frames, static_cast<uint64_t>(f.probe.frames));
}

TEST(TruthWhen, OutOfViewOfOneWaypointFliesTheFramesWithThatWaypointOutsideTheImageOnGroundTruth) {
  const Flight any = fly(TruthWhen::OutOfView, 0.0, 8.0);
  const Flight near = fly(TruthWhen::OutOfView, 0.0, 8.0, 1);
  ASSERT_GT(near.probe.out_of_view, 0);
  EXPECT_EQ(near.probe.mismatched_out_of_view, 0);
  EXPECT_LT(near.counted_truth, any.counted_truth) << "waypoint 1 alone is outside less often than any of five";
}

TEST(TruthWhen, RandomFliesTheAskedShareOfFramesOnGroundTruth) {
  const Flight f = fly(TruthWhen::Random, 0.3, 6.0);
  ASSERT_GT(f.probe.frames, 300);
  EXPECT_NEAR(double(f.probe.truth_frames) / f.probe.frames, 0.3, 0.06);
  EXPECT_EQ(f.counted_truth, static_cast<uint64_t>(f.probe.truth_frames));
}

TEST(TruthWhen, AfterResetFliesTheFramesOfTheFirstSecondsAfterEachResetOnGroundTruth) {
  // PID2 on the network's waypoints misses gates on the hairpin; each miss puts it back at rest.
  const Flight f = fly(TruthWhen::AfterReset, 0.0, 40.0, 0, 1.5);
  ASSERT_GE(f.probe.resets_us.size(), 2u) << "PID2 on perception must be reset twice in 40 s on the hairpin";
  EXPECT_EQ(f.probe.truth_before_any_reset, 0) << "the race's start is not a reset";
  EXPECT_EQ(f.probe.mismatched_after_reset, 0);
  // 1.5 s of 60 Hz frames after each reset (a reset may come sooner than 1.5 s after another).
  EXPECT_GE(f.probe.after_reset_truth, 85);
  EXPECT_LE(f.probe.after_reset_truth, static_cast<int>(f.probe.resets_us.size()) * 91);
  EXPECT_EQ(f.counted_truth, static_cast<uint64_t>(f.probe.truth_frames));
}

TEST(TruthWhen, IsRefusedWithoutPerceptionAndForAShareOutsideZeroToOne) {
  RaceOptions o;
  o.truth_frames.when = TruthWhen::OutOfView;
  const auto t = cfn::world::load_track(fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/train/train-04-hairpin.json");
  cfn::bridge::InProcessLink link;
  cfn::eval::Episode ep(link);
  EXPECT_THROW(ep.reset(t, o), std::invalid_argument);
  o.perception = true;
  o.truth_frames = {TruthWhen::Random, 1.5, 0};
  EXPECT_THROW(ep.reset(t, o), std::invalid_argument);
  o.truth_frames = {TruthWhen::OutOfView, 0.0, 6};
  EXPECT_THROW(ep.reset(t, o), std::invalid_argument);
  o.truth_frames = {TruthWhen::AfterReset, 0.0, 0, 0.0};
  EXPECT_THROW(ep.reset(t, o), std::invalid_argument);
}
