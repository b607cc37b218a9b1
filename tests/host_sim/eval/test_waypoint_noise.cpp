// Error on ground-truth waypoints (host_sim/eval/waypoint_noise.hpp): the random process's
// statistics (zero mean, the asked standard deviation, the asked correlation from tick to tick),
// its determinism by seed, the gain and offset, the refusals, and an episode sending the
// distorted waypoints to the firmware.
#include "host_sim/eval/waypoint_noise.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <vector>

#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/episode.hpp"

namespace fs = std::filesystem;
using cfn::eval::WaypointNoise;
using cfn::eval::WaypointNoiseOptions;
using Waypoints = std::array<Eigen::Vector3d, cfn::world::kWaypointCount>;

namespace {

constexpr double kTick_s = 1.0 / 60.0;

// n ticks of the error of one value (waypoint w, axis i), from zero waypoints.
std::vector<double> series(const WaypointNoiseOptions& o, uint64_t seed, int n, std::size_t w, int i) {
  WaypointNoise noise(o, kTick_s, seed);
  std::vector<double> e;
  for (int k = 0; k < n; ++k) {
    Waypoints p;
    for (auto& v : p) v.setZero();  // Eigen's default constructor leaves a vector unset
    noise.apply(p);
    e.push_back(p[w][i]);
  }
  return e;
}

struct Moments {
  double mean, sd, lag1;
};
Moments moments(const std::vector<double>& e) {
  double m = 0;
  for (double v : e) m += v;
  m /= double(e.size());
  double var = 0, cov = 0;
  for (std::size_t k = 0; k < e.size(); ++k) {
    var += (e[k] - m) * (e[k] - m);
    if (k > 0) cov += (e[k] - m) * (e[k - 1] - m);
  }
  return {m, std::sqrt(var / double(e.size())), cov / var};
}

}  // namespace

TEST(WaypointNoise, IndependentErrorsHaveZeroMeanTheAskedDeviationAndNoCorrelation) {
  for (std::size_t w : {std::size_t{0}, std::size_t{4}}) {
    for (int i = 0; i < 3; ++i) {
      const Moments m = moments(series({0.3, 0.0}, 7, 40000, w, i));
      EXPECT_NEAR(m.mean, 0.0, 0.01) << "wp" << w + 1 << " axis " << i;
      EXPECT_NEAR(m.sd, 0.3, 0.006) << "wp" << w + 1 << " axis " << i;
      EXPECT_NEAR(m.lag1, 0.0, 0.02) << "wp" << w + 1 << " axis " << i;
    }
  }
}

TEST(WaypointNoise, ACorrelationTimeKeepsTheDeviationAndCorrelatesNeighbouringTicks) {
  const Moments m = moments(series({0.5, 0.2}, 3, 200000, 2, 1));
  EXPECT_NEAR(m.sd, 0.5, 0.02) << "the process is stationary at sigma";
  EXPECT_NEAR(m.lag1, std::exp(-kTick_s / 0.2), 0.005);
  // The first tick already has the stationary spread (not sigma * sqrt(1 - a^2)).
  double first = 0;
  for (uint64_t s = 1; s <= 4000; ++s) first += std::pow(series({0.5, 0.2}, s, 1, 0, 0)[0], 2);
  EXPECT_NEAR(std::sqrt(first / 4000), 0.5, 0.02);
}

TEST(WaypointNoise, TheSameSeedGivesTheSameErrorsAndAnotherSeedOthers) {
  EXPECT_EQ(series({0.3, 0.1}, 5, 100, 1, 2), series({0.3, 0.1}, 5, 100, 1, 2));
  EXPECT_NE(series({0.3, 0.1}, 5, 100, 1, 2), series({0.3, 0.1}, 6, 100, 1, 2));
}

TEST(WaypointNoise, OffLeavesTheWaypointsAsTheyAre) {
  WaypointNoise noise({0.0, 0.5}, kTick_s, 1);
  Waypoints p;
  for (std::size_t w = 0; w < p.size(); ++w) p[w] = Eigen::Vector3d(double(w) + 1, 0.5, -0.25);
  const Waypoints before = p;
  noise.apply(p);
  EXPECT_EQ(p, before);
}

TEST(WaypointNoise, AGainAndAnOffsetDistortEveryWaypointAlike) {
  WaypointNoiseOptions o;
  o.gain = Eigen::Vector3d(0.8, 0.5, 1.0);
  o.offset_m = Eigen::Vector3d(0.1, 0.0, -0.25);
  WaypointNoise noise(o, kTick_s, 1);
  Waypoints p;
  for (std::size_t w = 0; w < p.size(); ++w) p[w] = Eigen::Vector3d(2.0 * double(w + 1), 1.0 - double(w), 0.5);
  const Waypoints truth = p;
  noise.apply(p);
  for (std::size_t w = 0; w < p.size(); ++w) {
    EXPECT_DOUBLE_EQ(p[w].x(), 0.8 * truth[w].x() + 0.1) << "wp" << w + 1;
    EXPECT_DOUBLE_EQ(p[w].y(), 0.5 * truth[w].y()) << "wp" << w + 1;
    EXPECT_DOUBLE_EQ(p[w].z(), truth[w].z() - 0.25) << "wp" << w + 1;
  }
}

TEST(WaypointNoise, ABearingGainTurnsEachWaypointKeepingItsDistanceAndHeight) {
  WaypointNoiseOptions o;
  o.bearing_gain = 0.5;
  WaypointNoise noise(o, kTick_s, 1);
  Waypoints p;
  p[0] = Eigen::Vector3d(4.0, 0.0, 1.0);                  // straight ahead: unchanged
  p[1] = Eigen::Vector3d(std::sqrt(3.0), 1.0, -0.5);      // 30 deg left -> 15 deg
  p[2] = Eigen::Vector3d(0.0, -3.0, 0.0);                 // 90 deg right -> 45 deg
  p[3] = Eigen::Vector3d(-2.0, 2.0, 0.0);                 // 135 deg left -> 67.5 deg
  p[4] = Eigen::Vector3d(1.0, 1.0, 2.0);                  // 45 deg -> 22.5 deg
  const Waypoints truth = p;
  noise.apply(p);
  for (std::size_t w = 0; w < p.size(); ++w) {
    const double before = std::atan2(truth[w].y(), truth[w].x()), after = std::atan2(p[w].y(), p[w].x());
    EXPECT_NEAR(after, 0.5 * before, 1e-12) << "wp" << w + 1;
    EXPECT_NEAR(std::hypot(p[w].x(), p[w].y()), std::hypot(truth[w].x(), truth[w].y()), 1e-12) << "wp" << w + 1;
    EXPECT_EQ(p[w].z(), truth[w].z()) << "wp" << w + 1;
  }
}

TEST(WaypointNoise, BadOptionsAreRefusedByName) {
  EXPECT_THROW(WaypointNoise({-0.1, 0.0}, kTick_s, 1), std::invalid_argument);
  EXPECT_THROW(WaypointNoise({0.1, std::nan("")}, kTick_s, 1), std::invalid_argument);
  WaypointNoiseOptions bad_gain;
  bad_gain.gain.y() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(WaypointNoise(bad_gain, kTick_s, 1), std::invalid_argument);
  try {
    WaypointNoise({0.1, -1.0}, kTick_s, 1);
    FAIL() << "a negative correlation time was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("correlation_s"), std::string::npos) << e.what();
  }
}

namespace {

// The waypoints of each firmware request beside the ground truth of the same camera tick.
class WaypointErrorProbe : public cfn::eval::EpisodeObserver {
 public:
  void on_exchange(const cfn::eval::Episode& ep, const cfn::bridge::FcRequest& req,
                   const cfn::bridge::FcResponse&) override {
    if (!req.waypoints_body) return;
    const auto& tick = ep.camera_tick();
    const Waypoints truth =
        cfn::world::ground_truth_waypoints(ep.centerline(), tick.progress_s, tick.position_m, tick.attitude);
    for (std::size_t w = 0; w < truth.size(); ++w) {
      sum_sq += ((*req.waypoints_body)[w] - truth[w]).squaredNorm();
      values += 3;
    }
  }
  double rms() const { return values ? std::sqrt(sum_sq / double(values)) : -1.0; }
  double sum_sq = 0;
  int values = 0;
};

double episode_rms(const WaypointNoiseOptions& noise) {
  cfn::eval::RaceOptions o;
  o.pilot = "pid1";
  o.waypoint_noise = noise;
  const cfn::world::Track track =
      cfn::world::load_track(fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/train/train-01-rounded-rectangle.json");
  cfn::bridge::InProcessLink link;
  cfn::eval::Episode ep(link);
  WaypointErrorProbe probe;
  ep.add_observer(probe);
  ep.reset(track, o);
  while (ep.time_us() < 3000000) ep.step();
  EXPECT_GT(probe.values, 100 * 15);
  return probe.rms();
}

}  // namespace

TEST(WaypointNoise, AnEpisodeSendsTheFirmwareTheNoisyGroundTruth) {
  EXPECT_EQ(episode_rms({}), 0.0) << "without noise the firmware gets the ground truth";
  EXPECT_NEAR(episode_rms({0.4, 0.0}), 0.4, 0.03);
}

TEST(WaypointNoise, AnEpisodeRefusesNoiseWithPerception) {
  cfn::eval::RaceOptions o;
  o.perception = true;
  o.waypoint_noise = {0.2, 0.0};
  const cfn::world::Track track =
      cfn::world::load_track(fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/train/train-01-rounded-rectangle.json");
  cfn::bridge::InProcessLink link;
  cfn::eval::Episode ep(link);
  EXPECT_THROW(ep.reset(track, o), std::invalid_argument);
}
