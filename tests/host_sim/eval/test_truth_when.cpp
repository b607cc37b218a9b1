// RaceOptions::truth_when, a perception flight's diagnostic: the frames it names are flown on
// ground-truth waypoints (the request's waypoint source switches), the others on the network's,
// and the episode counts them.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/episode.hpp"
#include "host_sim/render/camera.hpp"

namespace fs = std::filesystem;
using cfn::eval::RaceOptions;
using TruthWhen = cfn::eval::RaceOptions::TruthWhen;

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
    for (const auto& w : *req.waypoints_body)  // no noise: the ground truth
      out = out || !cfn::render::in_image(cfn::render::CameraParams{}, cfn::render::project_body_point({}, w));
    out_of_view += out ? 1 : 0;
    mismatched_out_of_view += out != truth ? 1 : 0;
  }
  int frames = 0, truth_frames = 0, out_of_view = 0, mismatched_out_of_view = 0;
};

struct Flight {
  SourceProbe probe;
  uint64_t counted_truth = 0, counted_frames = 0;
};

Flight fly(TruthWhen when, double share, double seconds, const char* track = "train-04-hairpin.json") {
  RaceOptions o;
  o.pilot = "pid2";
  o.perception = true;
  o.truth_when = when;
  o.truth_share = share;
  const auto t = cfn::world::load_track(fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/train" / track);
  cfn::bridge::InProcessLink link;
  cfn::eval::Episode ep(link);
  Flight f;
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

TEST(TruthWhen, RandomFliesTheAskedShareOfFramesOnGroundTruth) {
  const Flight f = fly(TruthWhen::Random, 0.3, 6.0);
  ASSERT_GT(f.probe.frames, 300);
  EXPECT_NEAR(double(f.probe.truth_frames) / f.probe.frames, 0.3, 0.06);
  EXPECT_EQ(f.counted_truth, static_cast<uint64_t>(f.probe.truth_frames));
}

TEST(TruthWhen, IsRefusedWithoutPerceptionAndForAShareOutsideZeroToOne) {
  RaceOptions o;
  o.truth_when = TruthWhen::OutOfView;
  const auto t = cfn::world::load_track(fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/train/train-04-hairpin.json");
  cfn::bridge::InProcessLink link;
  cfn::eval::Episode ep(link);
  EXPECT_THROW(ep.reset(t, o), std::invalid_argument);
  o.perception = true;
  o.truth_when = TruthWhen::Random;
  o.truth_share = 1.5;
  EXPECT_THROW(ep.reset(t, o), std::invalid_argument);
}
