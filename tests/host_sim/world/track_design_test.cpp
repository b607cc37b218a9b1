// The track files satisfy the design constraints: 7 train + 7 test (+ the generated ones), 6-15 gates a lap, inside
// the football-stadium field, flyable turns, no self-crossing at one height, gates above ground.
#include "host_sim/world/gate.hpp"
#include "tests/support/scratch.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <utility>

namespace {

namespace fs = std::filesystem;
using cfn::world::Centerline;

constexpr double kFieldHalfX_m = 55.0, kFieldHalfY_m = 35.0;
constexpr double kMinPointHeight_m = 1.5, kMaxPointHeight_m = 8.0;
constexpr double kMinTurnRadius_m = 6.0;       // flyable by a racing quad
constexpr double kMinSelfSeparation_m = 4.0;   // figure-eights cross at different heights
constexpr double kSelfSeparationArc_m = 20.0;  // ... between parts this far apart along the track

std::vector<fs::path> split_files(const char* split) {
  return cfn::world::list_track_files(fs::path(CFN_SOURCE_DIR) / "host_sim/tracks" / split);
}

TEST(TrackDesign, SevenTrainingAndSevenTestTracksNamedAfterTheirSplit) {
  for (const char* split : {"train", "test"}) {
    const auto files = split_files(split);
    EXPECT_EQ(files.size(), 7u) << split;
    for (const auto& f : files)
      EXPECT_EQ(f.stem().string().rfind(std::string(split) + "-", 0), 0u) << f.string();
  }
  EXPECT_TRUE(fs::exists(fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/test/test-01-oval.json"));
}

// The seeded random tracks (docs/training.md): the perception network's data also comes from
// 20 and chooses its epochs by flight on 6 held out; the CFN's learning has 24 generated
// courses more, and 8 held out; 20 more of the harder family are recorded on; 18 of all three
// families audit choices, and 30 more confirm one.
TEST(TrackDesign, TheGeneratedTrainingAndValidationSplitsHoldTheirCounts) {
  for (const auto& [split, count] : {std::pair<const char*, std::size_t>{"gen-train", 20u}, {"gen-val", 6u},
                                     {"gen-course-train", 24u}, {"gen-course-val", 8u},
                                     {"gen-hard-train", 20u}, {"gen-audit", 18u},
                                     {"gen-confirm", 30u}}) {
    const auto files = split_files(split);
    EXPECT_EQ(files.size(), count) << split;
    for (const auto& f : files)
      EXPECT_EQ(f.stem().string().rfind(std::string(split) + "-", 0), 0u) << f.string();
  }
}

TEST(TrackDesign, EveryTrackMeetsTheConstraints) {
  double test_min_radius = 1e9, test_max_radius = 0.0;
  for (const char* split :
       {"train", "test", "gen-train", "gen-val", "gen-course-train", "gen-course-val", "gen-hard-train",
        "gen-audit", "gen-confirm"}) {
    for (const auto& f : split_files(split)) {
      SCOPED_TRACE(f.string());
      const auto track = cfn::world::load_track(f);
      EXPECT_GE(track.gate_count(), 6);
      EXPECT_LE(track.gate_count(), 15);
      EXPECT_EQ(track.laps, 2);
      EXPECT_GE(track.corridor_half_width_m, 3.0);
      EXPECT_LE(track.corridor_half_width_m, 4.0);
      EXPECT_FALSE(track.path[0].gate.has_value());
      for (const auto& p : track.path) {
        EXPECT_LE(std::abs(p.pos.x()), kFieldHalfX_m);
        EXPECT_LE(std::abs(p.pos.y()), kFieldHalfY_m);
        EXPECT_GE(p.pos.z(), kMinPointHeight_m);
        EXPECT_LE(p.pos.z(), kMaxPointHeight_m);
        if (p.gate) {
          EXPECT_GE(p.gate->width_m, 2.0);
          EXPECT_LE(p.gate->width_m, 3.0);
          EXPECT_GE(p.gate->height_m, 2.0);
          EXPECT_LE(p.gate->height_m, 3.0);
          EXPECT_GT(p.pos.z() - 0.5 * p.gate->height_m - cfn::world::kGateFrameThickness_m, 0.0)
              << "gate frame in the ground";
        }
      }
      const Centerline c(track.points());
      const auto gates = cfn::world::make_gates(track, c);  // throws on a steep gate
      for (std::size_t i = 1; i < gates.size(); ++i) EXPECT_GT(gates[i].s, gates[i - 1].s);
      for (double s = 0.0; s < c.length(); s += 0.5) {
        const Eigen::Vector3d p = c.position(s);
        EXPECT_LE(std::abs(p.x()), kFieldHalfX_m) << "s = " << s;
        EXPECT_LE(std::abs(p.y()), kFieldHalfY_m) << "s = " << s;
        EXPECT_GT(p.z(), 1.0) << "s = " << s;
      }
      const double r = c.min_turn_radius_m();
      EXPECT_GE(r, kMinTurnRadius_m);
      if (std::string(split) == "test") {
        test_min_radius = std::min(test_min_radius, r);
        test_max_radius = std::max(test_max_radius, r);
      }
      // No part of the loop comes close to another part far from it along the track.
      std::vector<Eigen::Vector3d> samples;
      const double step = 1.0;
      for (double s = 0.0; s < c.length(); s += step) samples.push_back(c.position(s));
      double closest = 1e9;
      for (std::size_t i = 0; i < samples.size(); ++i)
        for (std::size_t j = i + 1; j < samples.size(); ++j) {
          const double arc = std::min((j - i) * step, c.length() - (j - i) * step);
          if (arc > kSelfSeparationArc_m) closest = std::min(closest, (samples[i] - samples[j]).norm());
        }
      EXPECT_GE(closest, kMinSelfSeparation_m);
    }
  }
  // A mix: the test set has a hairpin an aggressive pilot overshoots, and an easy track.
  EXPECT_LE(test_min_radius, 8.0);
  EXPECT_GE(test_max_radius, 12.0);
}

}  // namespace

TEST(TrackFiles, AFolderResolvesToItsSortedTracksAndAFileToItself) {
  const fs::path test_dir = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/test";
  const auto all = cfn::world::resolve_track_files(test_dir);
  ASSERT_EQ(all.size(), 7u);
  EXPECT_EQ(all.front().filename(), "test-01-oval.json");
  EXPECT_TRUE(std::is_sorted(all.begin(), all.end()));
  const auto one = cfn::world::resolve_track_files(test_dir / "test-03-hairpin.json");
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one.front().filename(), "test-03-hairpin.json");
}

TEST(TrackFiles, ACommaListConcatenatesItsEntriesInTheOrderGivenAndRefusesARepeat) {
  const fs::path tracks = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks";
  const auto both = cfn::world::resolve_track_files((tracks / "gen-val").string() + "," +
                                                    (tracks / "test/test-03-hairpin.json").string());
  ASSERT_EQ(both.size(), 7u);
  EXPECT_EQ(both.front().filename(), "gen-val-01-loop.json");
  EXPECT_EQ(both[5].filename(), "gen-val-06-stadium.json");
  EXPECT_EQ(both.back().filename(), "test-03-hairpin.json");
  const std::string twice = (tracks / "gen-val").string() + "," + (tracks / "gen-val/gen-val-02-eight.json").string();
  try {
    cfn::world::resolve_track_files(twice);
    FAIL() << "expected TrackError";
  } catch (const cfn::world::TrackError& e) {
    EXPECT_NE(std::string(e.what()).find("gen-val-02-eight.json: named twice"), std::string::npos) << e.what();
  }
  EXPECT_THROW(cfn::world::resolve_track_files((tracks / "gen-val").string() + ","), cfn::world::TrackError);
}

TEST(TrackFiles, AMissingPathOrAnEmptyFolderIsAnErrorNamingIt) {
  const fs::path missing = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/no-such-track.json";
  try {
    cfn::world::resolve_track_files(missing);
    FAIL() << "expected TrackError";
  } catch (const cfn::world::TrackError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-track.json"), std::string::npos) << e.what();
  }
  const fs::path empty = cfn::test_support::fresh_scratch_dir("empty-track-folder");
  EXPECT_THROW(cfn::world::resolve_track_files(empty), cfn::world::TrackError);
  fs::remove_all(empty);
}
