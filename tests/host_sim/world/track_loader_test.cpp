// The strict cfn-track-1 loader: every track in the repo loads; each kind of bad file is
// rejected with a TrackError that names the file and the field.
#include "host_sim/world/track.hpp"
#include "tests/support/scratch.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace {

using cfn::world::TrackError;
using nlohmann::json;
namespace fs = std::filesystem;

const std::string kSource = "tracks/x.json";

json good_track() {
  return json::parse(R"({
    "format": "cfn-track-1",
    "name": "x",
    "laps": 2,
    "corridor_half_width_m": 3.0,
    "path": [
      {"pos": [0.0, 0.0, 2.0]},
      {"pos": [18.0, 2.0, 2.5], "gate": {"width_m": 2.0, "height_m": 2.0}},
      {"pos": [30.0, 15.0, 3.0]},
      {"pos": [10.0, 20.0, 3.0], "gate": {"width_m": 2.5, "height_m": 2.0}}
    ]
  })");
}

// The error message of parsing `text`, or "" if it parsed.
std::string error_of_text(const std::string& text) {
  try {
    cfn::world::parse_track(text, kSource);
  } catch (const TrackError& e) {
    return e.what();
  }
  return "";
}

std::string error_of(const std::function<void(json&)>& edit) {
  json j = good_track();
  edit(j);
  return error_of_text(j.dump());
}

// The message starts with the source and the field, and says what is wrong.
void expect_error(const std::string& message, const std::string& field, const std::string& what) {
  const std::string prefix = kSource + ": " + field + ": ";
  EXPECT_EQ(message.rfind(prefix, 0), 0u) << "message: " << message << "\nexpected prefix: " << prefix;
  EXPECT_NE(message.find(what), std::string::npos) << "message: " << message << "\nexpected: " << what;
}

TEST(TrackLoader, ParsesAGoodTrackWithAllFields) {
  const auto t = cfn::world::parse_track(good_track().dump(), kSource);
  EXPECT_EQ(t.name, "x");
  EXPECT_EQ(t.laps, 2);
  EXPECT_DOUBLE_EQ(t.corridor_half_width_m, 3.0);
  ASSERT_EQ(t.path.size(), 4u);
  EXPECT_EQ(t.gate_count(), 2);
  EXPECT_FALSE(t.path[0].gate.has_value());
  ASSERT_TRUE(t.path[3].gate.has_value());
  EXPECT_DOUBLE_EQ(t.path[3].gate->width_m, 2.5);
  EXPECT_DOUBLE_EQ(t.path[1].pos.y(), 2.0);
}

TEST(TrackLoader, LapsDefaultToTwo) {
  json j = good_track();
  j.erase("laps");
  EXPECT_EQ(cfn::world::parse_track(j.dump(), kSource).laps, 2);
}

TEST(TrackLoader, RejectsAGateWidthThatIsNotPositiveWithTheExactMessage) {
  EXPECT_EQ(error_of([](json& j) { j["path"][3]["gate"]["width_m"] = -1; }),
            "tracks/x.json: path[3].gate.width_m: must be > 0, got -1");
}

TEST(TrackLoader, RejectsAGateHeightOfZero) {
  expect_error(error_of([](json& j) { j["path"][1]["gate"]["height_m"] = 0.0; }),
               "path[1].gate.height_m", "must be > 0");
}

TEST(TrackLoader, RejectsMissingKeys) {
  expect_error(error_of([](json& j) { j.erase("format"); }), "format", "missing");
  expect_error(error_of([](json& j) { j.erase("name"); }), "name", "missing");
  expect_error(error_of([](json& j) { j.erase("path"); }), "path", "missing");
  expect_error(error_of([](json& j) { j.erase("corridor_half_width_m"); }), "corridor_half_width_m",
               "missing");
  expect_error(error_of([](json& j) { j["path"][2].erase("pos"); }), "path[2].pos", "missing");
  expect_error(error_of([](json& j) { j["path"][1]["gate"].erase("width_m"); }),
               "path[1].gate.width_m", "missing");
}

TEST(TrackLoader, RejectsUnknownKeysAtEveryLevel) {
  expect_error(error_of([](json& j) { j["speed"] = 3; }), "speed", "unknown key");
  expect_error(error_of([](json& j) { j["path"][2]["yaw"] = 0; }), "path[2].yaw", "unknown key");
  expect_error(error_of([](json& j) { j["path"][1]["gate"]["depth_m"] = 1; }),
               "path[1].gate.depth_m", "unknown key");
}

TEST(TrackLoader, RejectsWrongTypes) {
  expect_error(error_of([](json& j) { j["laps"] = "two"; }), "laps", "must be an integer");
  expect_error(error_of([](json& j) { j["laps"] = 2.5; }), "laps", "must be an integer");
  expect_error(error_of([](json& j) { j["corridor_half_width_m"] = "3"; }),
               "corridor_half_width_m", "must be a number");
  expect_error(error_of([](json& j) { j["name"] = 7; }), "name", "must be a string");
  expect_error(error_of([](json& j) { j["path"] = json::object(); }), "path", "must be an array");
  expect_error(error_of([](json& j) { j["path"][2]["pos"] = {1.0, 2.0}; }), "path[2].pos",
               "array of 3 numbers");
  expect_error(error_of([](json& j) { j["path"][2]["pos"] = {1.0, 2.0, 3.0, 4.0}; }), "path[2].pos",
               "array of 3 numbers");
  expect_error(error_of([](json& j) { j["path"][2]["pos"][0] = true; }), "path[2].pos[0]",
               "must be a number");
  expect_error(error_of([](json& j) { j["path"][1]["gate"] = 2.0; }), "path[1].gate",
               "must be an object");
}

TEST(TrackLoader, RejectsFewerThanFourPoints) {
  expect_error(error_of([](json& j) { j["path"].erase(2); }), "path",
               "at least 4 points, got 3");
}

TEST(TrackLoader, RejectsAGateOnTheFirstPoint) {
  expect_error(error_of([](json& j) { j["path"][0]["gate"] = {{"width_m", 2.0}, {"height_m", 2.0}}; }),
               "path[0].gate", "carries no gate");
}

TEST(TrackLoader, RejectsAPointAtOrBelowTheGround) {
  expect_error(error_of([](json& j) { j["path"][2]["pos"][2] = 0.0; }), "path[2].pos[2]",
               "height must be > 0, got 0");
  expect_error(error_of([](json& j) { j["path"][1]["pos"][2] = -1.5; }), "path[1].pos[2]",
               "got -1.5");
}

TEST(TrackLoader, RejectsANonPositiveCorridor) {
  expect_error(error_of([](json& j) { j["corridor_half_width_m"] = 0; }), "corridor_half_width_m",
               "must be > 0, got 0");
}

TEST(TrackLoader, RejectsNonFiniteNumbers) {
  // JSON has no NaN literal: a NaN written by a careless tool arrives as null or as a literal.
  expect_error(error_of([](json& j) { j["path"][2]["pos"][1] = std::nan(""); }), "path[2].pos[1]",
               "must be a number, got null");
  std::string text = good_track().dump();
  text.replace(text.find("30.0"), 4, "1e999");  // overflows a double
  expect_error(error_of_text(text), "(syntax)", "number overflow");
  text = good_track().dump();
  text.replace(text.find("30.0"), 4, "NaN");
  expect_error(error_of_text(text), "(syntax)", "invalid JSON");
}

TEST(TrackLoader, RejectsBadJsonSyntax) {
  std::string text = good_track().dump();
  text.pop_back();  // the closing brace
  expect_error(error_of_text(text), "(syntax)", "invalid JSON");
  expect_error(error_of_text(""), "(syntax)", "invalid JSON");
}

TEST(TrackLoader, RejectsAWrongFormat) {
  expect_error(error_of([](json& j) { j["format"] = "cfn-track-2"; }), "format",
               "must be \"cfn-track-1\", got \"cfn-track-2\"");
}

TEST(TrackLoader, RejectsABadNameAndATopLevelThatIsNotAnObject) {
  expect_error(error_of([](json& j) { j["name"] = ""; }), "name", "must be non-empty");
  expect_error(error_of([](json& j) { j["name"] = "a/b"; }), "name", "must be non-empty");
  expect_error(error_of_text("[1, 2]"), "(top level)", "must be an object");
}

TEST(TrackLoader, RejectsCoincidentConsecutivePointsIncludingTheClosingPair) {
  expect_error(error_of([](json& j) { j["path"][2]["pos"] = j["path"][1]["pos"]; }), "path[2].pos",
               "to path[1]");
  expect_error(error_of([](json& j) { j["path"][3]["pos"] = {0.1, 0.0, 2.0}; }), "path[0].pos",
               "to path[3]");
}

TEST(TrackLoader, RejectsATrackWithoutGates) {
  expect_error(error_of([](json& j) {
                 j["path"][1].erase("gate");
                 j["path"][3].erase("gate");
               }),
               "path", "has no gate");
}

fs::path write_temp(const std::string& stem, const std::string& text) {
  const fs::path dir = cfn::test_support::fresh_scratch_dir("world_loader_test");
  const fs::path file = dir / (stem + ".json");
  std::ofstream(file) << text;
  return file;
}

TEST(TrackLoader, LoadsAFileAndRequiresItsStemToEqualTheName) {
  const fs::path ok = write_temp("x", good_track().dump());
  EXPECT_EQ(cfn::world::load_track(ok).name, "x");
  const fs::path renamed = write_temp("y", good_track().dump());
  try {
    cfn::world::load_track(renamed);
    ADD_FAILURE() << "a file whose stem differs from its name loaded";
  } catch (const TrackError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(renamed.string() + ": name: must equal the file name stem \"y\"", 0), 0u) << m;
  }
}

TEST(TrackLoader, NamesAFileThatCannotBeOpened) {
  const fs::path missing = cfn::test_support::scratch_path("world_loader_test") / "absent.json";
  try {
    cfn::world::load_track(missing);
    ADD_FAILURE() << "a missing file loaded";
  } catch (const TrackError& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": cannot open file");
  }
}

TEST(TrackLoader, EveryTrackFileInTheRepositoryLoads) {
  int loaded = 0;
  for (const char* split : {"train", "test"}) {
    for (const auto& f :
         cfn::world::list_track_files(fs::path(CFN_SOURCE_DIR) / "host_sim/tracks" / split)) {
      EXPECT_NO_THROW(cfn::world::load_track(f)) << f.string();
      ++loaded;
    }
  }
  EXPECT_EQ(loaded, 14);
}

}  // namespace
