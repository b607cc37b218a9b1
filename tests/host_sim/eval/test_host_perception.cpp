// RaceOptions::host_perception_model, a diagnostic: a trainer's float perception network run on
// the host on each camera frame, its waypoints sent to the firmware in place of the true ones.
#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <string>
#include <stdexcept>

#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/episode.hpp"
#include "host_sim/learn/model_file.hpp"
#include "host_sim/learn/perception_network.hpp"
#include "host_sim/world/waypoints.hpp"
#include "tests/support/scratch.hpp"

namespace fs = std::filesystem;
using cfn::eval::RaceOptions;

namespace {

// Per camera frame sent: the waypoints the request carries against the network's answer for
// that frame and against the ground truth of that moment.
// With an attitude network the network's answer is for the frame and the attitude of the camera
// tick (its bytes as the dataset stores them), and `level` also counts the answers the network
// gives for that frame with the vehicle level: an episode that left the attitude out would match
// those.
class WaypointProbe : public cfn::eval::EpisodeObserver {
 public:
  explicit WaypointProbe(cfn::learn::PerceptionNetwork* net) : net_(net) {}
  void on_exchange(const cfn::eval::Episode& ep, const cfn::bridge::FcRequest& req, const cfn::bridge::FcResponse&) override {
    if (!req.camera_frame) return;
    ++frames;
    sources_ground_truth += req.waypoint_source == cfn::proto::WaypointSource::GroundTruth ? 1 : 0;
    ASSERT_TRUE(req.waypoints_body.has_value());
    const auto& frame = *req.camera_frame;
    const auto& tick = ep.camera_tick();
    const int side = net_->architecture().side_inputs;
    // One sample a pass, as the episode runs it (a batch of two could round otherwise).
    auto answer = [&](const Eigen::Quaterniond& attitude) {
      cfn::learn::Model::Matrix x(1, static_cast<Eigen::Index>(frame.size()) + side);
      for (std::size_t j = 0; j < frame.size(); ++j) x(0, static_cast<Eigen::Index>(j)) = frame[j] / 255.0f;
      const auto att = cfn::learn::attitude_bytes(attitude);
      for (int k = 0; k < side; ++k) x(0, static_cast<Eigen::Index>(frame.size()) + k) = att[static_cast<std::size_t>(k)] / 255.0f;
      return net_->forward(x, false);
    };
    const cfn::learn::Model::Matrix y = answer(tick.attitude);
    const cfn::learn::Model::Matrix level = answer(Eigen::Quaterniond::Identity());
    const auto truth = cfn::world::ground_truth_waypoints(ep.centerline(), tick.progress_s, tick.position_m, tick.attitude);
    for (std::size_t i = 0; i < 5; ++i) {
      const auto k = static_cast<Eigen::Index>(3 * i);
      const Eigen::Vector3d net(y(0, k), y(0, k + 1), y(0, k + 2));
      equal_to_network += (*req.waypoints_body)[i] == net ? 1 : 0;
      equal_to_level += (*req.waypoints_body)[i] == Eigen::Vector3d(level(0, k), level(0, k + 1), level(0, k + 2)) ? 1 : 0;
      equal_to_truth += (*req.waypoints_body)[i] == truth[i] ? 1 : 0;
    }
  }
  int frames = 0, sources_ground_truth = 0, equal_to_network = 0, equal_to_truth = 0, equal_to_level = 0;

 private:
  cfn::learn::PerceptionNetwork* net_;
};

class HostPerception : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = cfn::test_support::scratch_path("host_perception_test.cfnm");
    const auto arch = cfn::learn::perception_architecture("wide-trunk");
    cfn::learn::save_model(cfn::learn::Model(arch.network_name, arch.layers, 11), file_);
    track_ = cfn::world::load_track(fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/train" / "train-04-hairpin.json");
  }
  void TearDown() override { fs::remove(file_); }
  // The first 0.5 s of a race of `pilot` on the hairpin with this network on the host, probed.
  WaypointProbe fly_half_second(const std::string& pilot, const fs::path& model, const std::string& arch) {
    RaceOptions o;
    o.pilot = pilot;
    o.host_perception_model = model;
    o.host_perception_arch = arch;
    net_.emplace(cfn::learn::PerceptionNetwork::load(model, cfn::learn::perception_architecture(arch)));
    cfn::bridge::InProcessLink link;
    cfn::eval::Episode ep(link);
    WaypointProbe probe(&*net_);
    ep.add_observer(probe);
    ep.reset(track_, o);
    while (ep.time_us() < 500000 && !ep.finished()) ep.step();
    return probe;
  }
  fs::path file_;
  cfn::world::Track track_;
  std::optional<cfn::learn::PerceptionNetwork> net_;
};

TEST_F(HostPerception, EveryCameraFrameSendsTheFloatNetworksWaypointsForThatFrame) {
  const WaypointProbe probe = fly_half_second("pid1", file_, "wide-trunk");
  EXPECT_EQ(probe.frames, 30);  // 0.5 s at 60 Hz
  EXPECT_EQ(probe.sources_ground_truth, probe.frames);  // the firmware flies the request's waypoints
  EXPECT_EQ(probe.equal_to_network, 5 * probe.frames);
  EXPECT_EQ(probe.equal_to_truth, 0);  // a random network is nowhere near the truth
}

TEST_F(HostPerception, AnAttitudeNetworkIsGivenEachFramesAttitude) {
  const fs::path file = cfn::test_support::scratch_path("host_perception_attitude_test.cfnm");
  cfn::learn::PerceptionNetwork::make(cfn::learn::perception_architecture("attitude"), 13).save(file);
  const WaypointProbe probe = fly_half_second("pid2", file, "attitude");  // PID2 pitches at once
  fs::remove(file);
  EXPECT_EQ(probe.frames, 30);
  EXPECT_EQ(probe.equal_to_network, 5 * probe.frames);
  EXPECT_LE(probe.equal_to_level, 5 * 2) << "the frames' answers are the level vehicle's: the attitude is left out";
}

TEST_F(HostPerception, AFileOfAnotherArchitectureOrACombinationWithPerceptionIsRefused) {
  cfn::bridge::InProcessLink link;
  cfn::eval::Episode ep(link);
  RaceOptions o;
  o.host_perception_model = file_;  // a wide-trunk file read as the spec's network
  EXPECT_THROW(ep.reset(track_, o), cfn::learn::ModelFileError);
  o.host_perception_arch = "wide-trunk";
  o.perception = true;
  EXPECT_THROW(ep.reset(track_, o), std::invalid_argument);
}

}  // namespace
