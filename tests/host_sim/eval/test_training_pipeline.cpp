// Smoke test of the whole neural-network loop on a few seconds of real simulator data:
// fly with the camera -> record -> train the CFN and the perception net (real specs, tiny data)
// -> save / load the model files -> quantize from the file and export C arrays to a scratch
// folder -> the exported arrays compile against the firmware headers -> the firmware int8
// kernels, run on those constants, agree bit for bit with the integer reference on the race's
// own camera frames and CFN inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "firmware/core/nn/network.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/dataset_recorder.hpp"
#include "host_sim/eval/race.hpp"
#include "host_sim/learn/model_file.hpp"
#include "host_sim/learn/trainer.hpp"
#include "tools/export/exporter.hpp"
#include "tools/export/firmware_view.hpp"
#include "tools/export/int8_reference.hpp"
#include "tests/support/scratch.hpp"

namespace {

namespace fs = std::filesystem;
namespace nn = cfn::nn;
namespace ex = cfn::exporter;
namespace learn = cfn::learn;
namespace spec = cfn::spec;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The firmware's view of a quantized network (tools/export/firmware_view.hpp); one at a time.
template <std::size_t N>
nn::QuantizedModel<N> firmware_model(const ex::QuantizedNetwork& q) {
  static std::vector<nn::InputQuantization> inputs;  // the view points into it
  return ex::firmware_view<N>(q, inputs);
}

std::string hash_literal(uint64_t h) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "0x%016llXULL", static_cast<unsigned long long>(h));
  return buf;
}

// -fsyntax-only of the generated .cpp with its header in place of firmware/weights/<net>_weights.h.
int compile_generated(const fs::path& dir, const ex::GeneratedFiles& files, std::string* log) {
  const fs::path inc = dir / "inc" / "firmware" / "weights";
  fs::create_directories(inc);
  fs::copy_file(dir / files.header_name, inc / files.header_name, fs::copy_options::overwrite_existing);
  const fs::path log_file = dir / (files.source_name + ".log");
  const std::string cmd = std::string(CFN_CXX_COMPILER) + " -std=c++17 -fsyntax-only -Wall -Werror -I" +
                          (dir / "inc").string() + " -I" + CFN_SOURCE_DIR + " " + (dir / files.source_name).string() +
                          " > " + log_file.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  *log = read(log_file);
  return rc;
}

class TrainingPipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(cfn::test_support::scratch_path("training_pipeline"));
    fs::create_directories(*dir_);
    // 3 s of a training track with the camera on (180 frames): the tiny dataset.
    recorder_ = new cfn::eval::DatasetRecorder({0.5, 1});
    cfn::eval::RaceOptions o;
    o.track_file = fs::path(CFN_SOURCE_DIR) / "host_sim/tracks/train/train-01-rounded-rectangle.json";
    o.pilot = "pid1";
    o.camera = true;
    o.out_dir = *dir_;
    o.time_limit_s = 3.0;
    o.time_limit_ends_race = true;
    o.show_progress = false;
    o.on_camera_frame = [](const cfn::eval::CameraSample& s) { recorder_->add(s); };
    cfn::bridge::InProcessLink link;
    cfn::eval::run_race(o, link);
    recorder_->end_run();
    learn::save_dataset(recorder_->perception(), *dir_ / "perception.ds");
    learn::save_dataset(recorder_->cfn(), *dir_ / "cfn.ds");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete recorder_;
    delete dir_;
  }

  // Trains `model` on the dataset file, checks the loss fell, saves it and returns the path.
  static fs::path train_and_save(learn::Model& model, const fs::path& data, int epochs, float lr) {
    const learn::Dataset d = learn::load_dataset(data);
    learn::TrainOptions o;
    o.epochs = epochs;
    o.batch = 16;
    o.lr = lr;
    o.seed = 7;
    const float before = learn::evaluate(model, d, o);
    const auto report = learn::train_regression(model, d, learn::Dataset(), o);
    const float after = learn::evaluate(model, d, o);
    EXPECT_EQ(report.epochs.size(), static_cast<std::size_t>(epochs));
    EXPECT_LT(after, 0.8f * before) << model.name() << ": loss " << before << " -> " << after;
    const fs::path file = *dir_ / (model.name() + ".cfnm");
    learn::save_model(model, file);
    return file;
  }

  static fs::path* dir_;
  static cfn::eval::DatasetRecorder* recorder_;
};

fs::path* TrainingPipeline::dir_ = nullptr;
cfn::eval::DatasetRecorder* TrainingPipeline::recorder_ = nullptr;

TEST_F(TrainingPipeline, RaceRecordingGivesBothDatasets) {
  EXPECT_EQ(recorder_->perception().size(), 180u);
  EXPECT_EQ(recorder_->perception().input_size(), spec::perception::kLayers.front().in_size());
  EXPECT_GT(recorder_->cfn().size(), 150u) << "PID1 stays on track at the start";
  EXPECT_EQ(learn::load_dataset(*dir_ / "cfn.ds").size(), recorder_->cfn().size());
}

TEST_F(TrainingPipeline, CfnTrainsSavesLoadsAndRunsBitExactInTheFirmwareKernels) {
  learn::Model model = learn::make_model(spec::cfn_net::kLayers, 3, "cfn");
  const fs::path file = train_and_save(model, *dir_ / "cfn.ds", 30, 3e-3f);

  // The file gives back the same network.
  learn::Model loaded = learn::load_model(file, spec::cfn_net::kLayers, "cfn");
  const learn::Dataset d = learn::load_dataset(*dir_ / "cfn.ds");
  EXPECT_EQ(loaded.forward(d.inputs(), false), model.forward(d.inputs(), false));

  // Quantize from the model file, as `cfn export --net cfn --model` does.
  cfn::eval::write_calibration_inputs(d, 64, *dir_ / "cfn_calib.txt");
  const auto calib = ex::load_calibration(ex::NetId::Cfn, (*dir_ / "cfn_calib.txt").string());
  const ex::QuantizedNetwork q =
      ex::quantize_for_firmware(ex::NetId::Cfn, ex::load_model_weights(ex::NetId::Cfn, file.string()), calib);
  const ex::GeneratedFiles files = ex::generate_c_arrays(q, ex::NetId::Cfn, "training pipeline smoke test");
  ex::write_files(files, dir_->string());
  EXPECT_NE(read(*dir_ / files.header_name).find(hash_literal(ex::model_hash(q))), std::string::npos);
  std::string log;
  EXPECT_EQ(compile_generated(*dir_, files, &log), 0) << log;

  const auto model_q = firmware_model<spec::cfn_net::kLayers.size()>(q);
  EXPECT_EQ(nn::compute_model_hash(spec::cfn_net::kLayers, model_q), ex::model_hash(q));
  nn::CfnNet net(model_q);
  int mismatches = 0;
  for (std::size_t i = 0; i < d.size(); i += 3) {
    int32_t in_q16[spec::cfn_net::kInputs];
    std::vector<int8_t> in;
    for (int j = 0; j < spec::cfn_net::kInputs; ++j) {
      in_q16[j] = static_cast<int32_t>(std::lround(static_cast<double>(d.input_row(i)[j]) * 65536.0));
      in.push_back(ex::reference_quantize_q16(q, j, in_q16[j]));
    }
    const auto expected = ex::reference_network(q, in);
    int32_t taer[spec::kStickValues];
    ASSERT_EQ(static_cast<int>(net.infer(in_q16, taer)), static_cast<int>(nn::Status::Ok));
    for (int j = 0; j < spec::kStickValues; ++j) {
      mismatches += net.raw_output()[static_cast<std::size_t>(j)] != expected[static_cast<std::size_t>(j)];
      mismatches += taer[j] != ex::reference_dequantize_q16(q, expected[static_cast<std::size_t>(j)]);
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST_F(TrainingPipeline, PerceptionTrainsSavesLoadsAndRunsBitExactOnTheRaceFrames) {
  learn::Model model = learn::make_model(spec::perception::kLayers, 3, "perception");
  const fs::path file = train_and_save(model, *dir_ / "perception.ds", 2, 1e-3f);

  learn::Model loaded = learn::load_model(file, spec::perception::kLayers, "perception");
  const learn::Dataset d = learn::load_dataset(*dir_ / "perception.ds");
  const std::vector<std::size_t> rows{0, 60, 179};
  EXPECT_EQ(loaded.forward(d.gather_inputs(rows), false), model.forward(d.gather_inputs(rows), false));

  cfn::eval::write_calibration_frames(recorder_->perception(), 32, *dir_ / "calib.frames");
  const auto calib = ex::load_calibration(ex::NetId::Perception, (*dir_ / "calib.frames").string());
  const ex::QuantizedNetwork q = ex::quantize_for_firmware(
      ex::NetId::Perception, ex::load_model_weights(ex::NetId::Perception, file.string()), calib);
  EXPECT_EQ(q.input.zero_point, -128) << "camera input: pixel - 128";
  const ex::GeneratedFiles files = ex::generate_c_arrays(q, ex::NetId::Perception, "training pipeline smoke test");
  ex::write_files(files, dir_->string());
  EXPECT_NE(read(*dir_ / files.header_name).find(hash_literal(ex::model_hash(q))), std::string::npos);
  std::string log;
  EXPECT_EQ(compile_generated(*dir_, files, &log), 0) << log;

  const auto model_q = firmware_model<spec::perception::kLayers.size()>(q);
  EXPECT_EQ(nn::compute_model_hash(spec::perception::kLayers, model_q), ex::model_hash(q));
  auto perception = std::make_unique<nn::Perception>(model_q);
  const learn::Dataset& frames = recorder_->perception();
  int mismatches = 0, checked = 0;
  for (std::size_t f = 0; f < frames.size(); f += 15, ++checked) {
    const uint8_t* frame = frames.input_bytes(f);
    std::vector<int8_t> in;
    for (int i = 0; i < 3072; ++i) in.push_back(static_cast<int8_t>(frame[i] - 128));
    const auto expected = ex::reference_network(q, in);
    int32_t waypoints[spec::kWaypointValues];
    ASSERT_EQ(static_cast<int>(perception->infer(frame, waypoints)), static_cast<int>(nn::Status::Ok));
    for (int j = 0; j < spec::kWaypointValues; ++j) {
      mismatches += perception->raw_output()[static_cast<std::size_t>(j)] != expected[static_cast<std::size_t>(j)];
      mismatches += waypoints[j] != ex::reference_dequantize_q16(q, expected[static_cast<std::size_t>(j)]);
    }
  }
  EXPECT_EQ(checked, 12);
  EXPECT_EQ(mismatches, 0);
}

}  // namespace
