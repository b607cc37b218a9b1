// Model and dataset files: exact round trips, atomic writes, and a named error for every kind
// of bad file.
#include <gtest/gtest.h>

#include <fstream>

#include "host_sim/learn/dataset.hpp"
#include "host_sim/learn/model_file.hpp"
#include "tests/support/scratch.hpp"

namespace cfn::learn {
namespace {

namespace fs = std::filesystem;

class LearnFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = cfn::test_support::fresh_scratch_dir(
        "learn_files_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<char> read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  void write(const fs::path& p, const std::vector<char>& bytes) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  // A saved CFN model file (it has dropout, so the flags are in the file too).
  fs::path saved_cfn() {
    const fs::path p = dir_ / "cfn.cfnmodel";
    save_model(make_model(spec::cfn_net::kLayers, 3, "cfn"), p);
    return p;
  }
  // Loads with the CFN spec and returns the problem it reports (fails the test if none).
  ModelFileProblem problem_loading(const fs::path& p) {
    try {
      load_model(p, spec::cfn_net::kLayers, "cfn");
    } catch (const ModelFileError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << "names the file: " << e.what();
      EXPECT_NE(std::string(e.what()).find(to_string(e.problem())), std::string::npos) << e.what();
      return e.problem();
    }
    ADD_FAILURE() << "loading " << p << " did not throw";
    return ModelFileProblem::CannotOpen;
  }

  fs::path dir_;
};

TEST_F(LearnFiles, ModelRoundTripGivesBitIdenticalOutputs) {
  Model m = make_model(spec::perception::kLayers, 42, "perception");
  const fs::path p = dir_ / "perception.cfnmodel";
  save_model(m, p);
  Model back = load_model(p, spec::perception::kLayers, "perception");
  EXPECT_EQ(back.name(), "perception");
  Rng rng(1);
  Eigen::MatrixXf x(4, m.input_size());
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.uniform());
  const Eigen::MatrixXf a = m.forward(x, false), b = back.forward(x, false);
  ASSERT_EQ(a.size(), b.size());
  for (Eigen::Index i = 0; i < a.size(); ++i) EXPECT_EQ(a.data()[i], b.data()[i]) << i;
  // Dropout flags come back from the file, so training can continue.
  for (std::size_t i = 0; i < spec::perception::kLayers.size(); ++i)
    EXPECT_TRUE(same_shape(back.layers()[i], spec::perception::kLayers[i])) << i;
}

TEST_F(LearnFiles, End2EndRoundTripGivesBitIdenticalOutputs) {
  End2EndModel m = make_end2end(spec::end2end::kTrunk, spec::end2end::kHead, 7);
  const fs::path p = dir_ / "end2end.cfnmodel";
  save_model(m, p);
  End2EndModel back = load_end2end(p, spec::end2end::kTrunk, spec::end2end::kHead);
  Rng rng(2);
  Eigen::MatrixXf x(2, m.input_size());
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.uniform());
  const Eigen::MatrixXf a = m.forward(x, false), b = back.forward(x, false);
  for (Eigen::Index i = 0; i < a.size(); ++i) EXPECT_EQ(a.data()[i], b.data()[i]) << i;
}

TEST_F(LearnFiles, SaveReplacesAtomicallyAndLeavesNoTemporaryFile) {
  const fs::path p = saved_cfn();
  save_model(make_model(spec::cfn_net::kLayers, 4, "cfn"), p);  // over the existing file
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir_)) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "cfn.cfnmodel");
  }
  EXPECT_EQ(entries, 1);
  EXPECT_EQ(load_model(p, spec::cfn_net::kLayers).weights().layers[0].weights,
            make_model(spec::cfn_net::kLayers, 4, "cfn").weights().layers[0].weights);
}

TEST_F(LearnFiles, SaveIntoAMissingDirectoryFailsWithWriteFailed) {
  try {
    save_model(make_model(spec::cfn_net::kLayers, 4, "cfn"), dir_ / "no_such_dir" / "m.cfnmodel");
    FAIL() << "expected ModelFileError";
  } catch (const ModelFileError& e) {
    EXPECT_EQ(e.problem(), ModelFileProblem::WriteFailed);
  }
}

TEST_F(LearnFiles, MissingFileIsCannotOpen) {
  EXPECT_EQ(problem_loading(dir_ / "absent.cfnmodel"), ModelFileProblem::CannotOpen);
}

TEST_F(LearnFiles, BadMagicIsReported) {
  const fs::path p = saved_cfn();
  std::vector<char> bytes = read(p);
  bytes[3] = 'X';
  write(p, bytes);
  EXPECT_EQ(problem_loading(p), ModelFileProblem::BadMagic);
}

TEST_F(LearnFiles, WrongVersionIsReported) {
  const fs::path p = saved_cfn();
  std::vector<char> bytes = read(p);
  bytes[8] = 2;  // little-endian u32 after the magic
  write(p, bytes);
  EXPECT_EQ(problem_loading(p), ModelFileProblem::WrongVersion);
}

TEST_F(LearnFiles, TruncatedFileIsReportedWhereverItIsCut) {
  const fs::path p = saved_cfn();
  const std::vector<char> whole = read(p);
  for (std::size_t keep : {std::size_t{0}, std::size_t{5}, std::size_t{10}, std::size_t{20}, std::size_t{40},
                           whole.size() / 2, whole.size() - 1}) {
    write(p, std::vector<char>(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(keep)));
    EXPECT_EQ(problem_loading(p), ModelFileProblem::Truncated) << "kept " << keep << " bytes";
  }
}

TEST_F(LearnFiles, TrailingBytesAreReported) {
  const fs::path p = saved_cfn();
  std::vector<char> bytes = read(p);
  bytes.push_back(0);
  write(p, bytes);
  EXPECT_EQ(problem_loading(p), ModelFileProblem::TrailingBytes);
}

TEST_F(LearnFiles, FlippedWeightBitIsAChecksumMismatch) {
  const fs::path p = saved_cfn();
  std::vector<char> bytes = read(p);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x10);
  write(p, bytes);
  EXPECT_EQ(problem_loading(p), ModelFileProblem::ChecksumMismatch);
}

TEST_F(LearnFiles, FlippedChecksumBitIsAChecksumMismatch) {
  const fs::path p = saved_cfn();
  std::vector<char> bytes = read(p);
  bytes.back() = static_cast<char>(bytes.back() ^ 0x01);
  write(p, bytes);
  EXPECT_EQ(problem_loading(p), ModelFileProblem::ChecksumMismatch);
}

TEST_F(LearnFiles, ShapeThatDiffersFromTheExpectedSpecIsNamed) {
  const fs::path p = saved_cfn();
  std::array<spec::Layer, 4> other = spec::cfn_net::kLayers;
  other[1].out_c = 33;
  other[2].in_c = 33;
  try {
    load_model(p, other);
    FAIL() << "expected ModelFileError";
  } catch (const ModelFileError& e) {
    EXPECT_EQ(e.problem(), ModelFileProblem::ShapeMismatch);
    EXPECT_NE(std::string(e.what()).find("layer 1 out_c is 32 in the file, the spec expects 33"), std::string::npos)
        << e.what();
  }
  try {
    load_model(p, spec::perception::kLayers);
    FAIL() << "expected ModelFileError";
  } catch (const ModelFileError& e) {
    EXPECT_EQ(e.problem(), ModelFileProblem::ShapeMismatch) << e.what();
  }
  std::array<spec::Layer, 4> no_dropout = spec::cfn_net::kLayers;
  no_dropout[1].dropout_after = false;
  EXPECT_THROW(load_model(p, no_dropout), ModelFileError);
}

TEST_F(LearnFiles, WrongNetworkNameIsReported) {
  const fs::path p = saved_cfn();
  try {
    load_model(p, spec::cfn_net::kLayers, "perception");
    FAIL() << "expected ModelFileError";
  } catch (const ModelFileError& e) {
    EXPECT_EQ(e.problem(), ModelFileProblem::NameMismatch);
  }
}

TEST_F(LearnFiles, DatasetRoundTripIsExact) {
  Dataset d(5, 2);
  Rng rng(3);
  for (int s = 0; s < 17; ++s) {
    Eigen::VectorXf in(5), t(2);
    for (int i = 0; i < 5; ++i) in[i] = static_cast<float>(rng.normal());
    t << static_cast<float>(rng.normal()), -1.0f;
    d.append(in, t);
  }
  const fs::path p = dir_ / "d.cfndata";
  save_dataset(d, p);
  const Dataset back = load_dataset(p);
  ASSERT_EQ(back.size(), 17u);
  EXPECT_EQ(back.inputs(), d.inputs());
  EXPECT_EQ(back.targets(), d.targets());
}

TEST_F(LearnFiles, Uint8DatasetRoundTripKeepsTheBytesAndReadsAsByteOver255) {
  Dataset d(6, 2, InputEncoding::Unit8);
  for (int s = 0; s < 9; ++s) {
    const uint8_t in[6] = {0, 255, static_cast<uint8_t>(s), static_cast<uint8_t>(28 * s), 128, 7};
    const float t[2] = {static_cast<float>(s) * 0.5f, -1.25f};
    d.append_bytes(in, t);
  }
  const fs::path p = dir_ / "u8.cfndata";
  save_dataset(d, p);
  EXPECT_EQ(fs::file_size(p), 32u + 9u * (6u + 2u * 4u) + 8u) << "one byte per input value";
  const Dataset back = load_dataset(p);
  ASSERT_EQ(back.input_encoding(), InputEncoding::Unit8);
  ASSERT_EQ(back.size(), 9u);
  for (std::size_t i = 0; i < 9; ++i)
    EXPECT_EQ(std::vector<uint8_t>(back.input_bytes(i), back.input_bytes(i) + 6),
              std::vector<uint8_t>(d.input_bytes(i), d.input_bytes(i) + 6));
  EXPECT_EQ(back.targets(), d.targets());
  const Eigen::MatrixXf in = back.inputs();
  EXPECT_FLOAT_EQ(in(3, 1), 1.0f);
  EXPECT_FLOAT_EQ(in(3, 3), 84.0f / 255.0f);
  EXPECT_EQ(back.subset({4, 1}).gather_inputs({0}), back.gather_inputs({4}));
  EXPECT_THROW(d.append(std::vector<float>(6, 0.0f), std::vector<float>(2, 0.0f)), std::invalid_argument);
  // A flipped byte inside the frames is caught by the checksum of the streamed read.
  std::vector<char> b = read(p);
  b[40] = static_cast<char>(b[40] ^ 0x01);
  write(p, b);
  try {
    load_dataset(p);
    ADD_FAILURE() << "no error";
  } catch (const DatasetFileError& e) {
    EXPECT_EQ(e.problem(), DatasetFileProblem::ChecksumMismatch);
  }
}

TEST_F(LearnFiles, BadDatasetFilesGiveTheirNamedErrors) {
  Dataset d(3, 1);
  d.append(std::vector<float>{1, 2, 3}, std::vector<float>{4});
  const fs::path p = dir_ / "d.cfndata";
  save_dataset(d, p);
  const std::vector<char> whole = read(p);
  auto problem = [&](std::vector<char> bytes) {
    write(p, bytes);
    try {
      load_dataset(p);
    } catch (const DatasetFileError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
      return e.problem();
    }
    ADD_FAILURE() << "no error";
    return DatasetFileProblem::CannotOpen;
  };
  std::vector<char> b = whole;
  b[0] = 'X';
  EXPECT_EQ(problem(b), DatasetFileProblem::BadMagic);
  b = whole;
  b[8] = 9;
  EXPECT_EQ(problem(b), DatasetFileProblem::WrongVersion);
  EXPECT_EQ(problem(std::vector<char>(whole.begin(), whole.end() - 3)), DatasetFileProblem::Truncated);
  b = whole;
  b[30] = static_cast<char>(b[30] ^ 0x40);  // the input encoding field
  EXPECT_EQ(problem(b), DatasetFileProblem::BadHeader);
  b = whole;
  b[34] = static_cast<char>(b[34] ^ 0x40);  // inside the first sample
  EXPECT_EQ(problem(b), DatasetFileProblem::ChecksumMismatch);
}

TEST_F(LearnFiles, DatasetAppendRejectsWrongSampleLength) {
  Dataset d(3, 1);
  EXPECT_THROW(d.append(std::vector<float>{1, 2}, std::vector<float>{4}), std::invalid_argument);
}

}  // namespace
}  // namespace cfn::learn
