// The exporter's files: the committed weights are exactly what `cfn export --random-seed 1`
// writes, the golden vectors are current, the headers carry no float, a stale header does
// not build, and bad inputs are reported with the file and field.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "tools/export/exporter.hpp"
#include "tools/export/golden.hpp"
#include "tools/export/random_model.hpp"
#include "tests/tools/export/committed_weights.hpp"
#include "tests/support/scratch.hpp"

namespace {

using namespace cfn::exporter;
namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

GeneratedFiles seed_one(NetId id) {
  if (id == NetId::Perception) {
    return generate_c_arrays(shipped_perception_network(CFN_SOURCE_DIR), id, shipped_perception_provenance(CFN_SOURCE_DIR));
  }
  const auto calib = random_calibration(id, 1, kDefaultCalibrationCount);
  return generate_c_arrays(quantize_for_firmware(id, random_model(id, 1), calib), id,
                           random_provenance(id, 1, static_cast<int>(calib.size())));
}

// A fresh scratch folder of the test's own (tests/support/scratch.hpp), removed at its end.
class ScratchDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = cfn::test_support::fresh_scratch_dir(std::string("export_test_") +
                                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST(ExportedFiles, CommittedWeightsAreExactlyTheirRecordedExports) {
  // Perception: the export of the shipped trained model; CFN: the export of the learned model file.
  for (NetId id : {NetId::Perception, NetId::Cfn}) {
    const GeneratedFiles f = cfn::exporter::committed::files(id);
    const fs::path dir = fs::path(CFN_SOURCE_DIR) / "firmware" / "weights";
    EXPECT_TRUE(read(dir / f.header_name) == f.header) << f.header_name << " differs: re-run cfn export";
    EXPECT_TRUE(read(dir / f.source_name) == f.source) << f.source_name << " differs: re-run cfn export";
  }
}

TEST(ExportedFiles, GoldenHeaderIsCurrent) {
  const fs::path p = fs::path(CFN_SOURCE_DIR) / "tests/firmware/core/nn/golden/nn_golden.h";
  EXPECT_TRUE(read(p) == generate_golden_header()) << p << " is stale: run `cfn nn golden`";
  const fs::path f = fs::path(CFN_SOURCE_DIR) / "tests/firmware/core/nn/golden/perception_golden.h";
  EXPECT_TRUE(read(f) == generate_perception_golden_header()) << f << " is stale: run `cfn nn golden`";
}

TEST(ExportedFiles, HeaderSaysRandomInitAndHoldsNoFloatOutsideComments) {
  const GeneratedFiles f = seed_one(NetId::Cfn);
  EXPECT_NE(f.header.find("RANDOM INITIALISATION"), std::string::npos);
  EXPECT_NE(f.header.find("--random-seed 1"), std::string::npos);
  const std::regex floating(R"((\bfloat\b|\bdouble\b|[0-9]\.[0-9]|[0-9]e-?[0-9]))");
  for (const std::string* text : {&f.header, &f.source}) {
    std::istringstream lines(*text);
    int n = 0;
    for (std::string line; std::getline(lines, line);) {
      ++n;
      const auto comment = line.find("//");
      const std::string code = line.substr(0, comment);
      EXPECT_FALSE(std::regex_search(code, floating)) << "line " << n << ": " << line;
    }
  }
  EXPECT_NE(f.header.find("// Float scales"), std::string::npos);  // the scales live in comments
}

TEST_F(ScratchDir, WriteFilesWritesBothAndMissingFolderIsAnError) {
  const GeneratedFiles f = seed_one(NetId::Cfn);
  write_files(f, dir_.string());
  EXPECT_TRUE(read(dir_ / "cfn_weights.h") == f.header);
  EXPECT_TRUE(read(dir_ / "cfn_weights.cpp") == f.source);
  try {
    write_files(f, (dir_ / "missing").string());
    FAIL() << "no error for a missing folder";
  } catch (const ExportError& e) {
    EXPECT_NE(std::string(e.what()).find("missing/cfn_weights.h"), std::string::npos) << e.what();
  }
}

int compile(const fs::path& source) {
  const std::string cmd = std::string(CFN_CXX_COMPILER) + " -std=c++17 -fsyntax-only -I" + CFN_SOURCE_DIR + " " +
                          source.string() + " > " + (source.string() + ".log") + " 2>&1";
  return std::system(cmd.c_str());
}

TEST_F(ScratchDir, StaleHeaderDoesNotBuildAndCurrentOneDoes) {
  // The CFN with a 65-unit first layer: an export made before a spec change.
  std::array<cfn::spec::Layer, 4> stale = cfn::spec::cfn_net::kLayers;
  stale[0] = cfn::spec::dense(cfn::spec::cfn_net::kInputs, 65, true);
  stale[1] = cfn::spec::dense(65, 32, true);
  const auto net = random_layers("cfn", stale.data(), stale.size(), 9);
  const auto q = quantize(net, random_cfn_inputs(9, 8), InputKind::Calibrated);
  const GeneratedFiles bad = generate_c_arrays(q, NetId::Cfn, "stale test");
  fs::create_directories(dir_ / "stale");
  write_files(bad, (dir_ / "stale").string());
  std::ofstream(dir_ / "stale" / "use.cpp") << "#include \"" << (dir_ / "stale" / "cfn_weights.cpp").string() << "\"\n";
  // The generated .cpp includes "firmware/weights/cfn_weights.h": point that at the scratch copy.
  fs::create_directories(dir_ / "inc" / "firmware" / "weights");
  fs::copy_file(dir_ / "stale" / "cfn_weights.h", dir_ / "inc" / "firmware" / "weights" / "cfn_weights.h");
  const std::string cmd = std::string(CFN_CXX_COMPILER) + " -std=c++17 -fsyntax-only -I" + (dir_ / "inc").string() +
                          " -I" + CFN_SOURCE_DIR + " " + (dir_ / "stale" / "use.cpp").string() + " > " +
                          (dir_ / "stale.log").string() + " 2>&1";
  EXPECT_NE(std::system(cmd.c_str()), 0) << "a stale header compiled";
  EXPECT_NE(read(dir_ / "stale.log").find("is stale"), std::string::npos) << read(dir_ / "stale.log");

  const GeneratedFiles good = seed_one(NetId::Cfn);
  write_files(good, dir_.string());
  std::ofstream(dir_ / "good.cpp") << "#include \"" << (dir_ / "cfn_weights.h").string() << "\"\n";
  EXPECT_EQ(compile(dir_ / "good.cpp"), 0) << read(dir_ / "good.cpp.log");
}

TEST_F(ScratchDir, CalibrationFilesAreCheckedWithFileAndLine) {
  std::ofstream(dir_ / "frames.raw", std::ios::binary) << std::string(3072 * 2 + 5, '\x10');
  try {
    load_calibration(NetId::Perception, (dir_ / "frames.raw").string());
    FAIL() << "no error for a partial frame";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("frames.raw: size 6149"), std::string::npos) << e.what();
  }
  std::ofstream(dir_ / "ok.raw", std::ios::binary) << std::string(3072 * 2, '\xff');
  const auto frames = load_calibration(NetId::Perception, (dir_ / "ok.raw").string());
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_FLOAT_EQ(frames[1][0], 1.0f);

  {
    std::ofstream c(dir_ / "cfn.txt");
    c << "# comment line\n";
    for (int i = 0; i < 20; ++i) c << i << (i < 19 ? ", " : "\n");
    for (int i = 0; i < 19; ++i) c << i << " ";
    c << "\n";
  }
  try {
    load_calibration(NetId::Cfn, (dir_ / "cfn.txt").string());
    FAIL() << "no error for a short line";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("cfn.txt:3: 19 values"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_calibration(NetId::Cfn, (dir_ / "absent.txt").string()), ModelError);
  EXPECT_THROW(parse_net_id("end2end"), ModelError);
}

}  // namespace
