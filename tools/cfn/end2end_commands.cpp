// `cfn end2end record | train`: the End2End baseline's dataset (host_sim/eval/end2end_recorder.hpp:
// flown views and perturbed views labelled by the PID pilot's corrective sticks) and its training
// (learn::End2EndModel, shared/nn/network_spec.hpp end2end). It flies in `cfn eval` as
// `end2end=FILE` (int8 through the firmware kernels, host_sim/eval/policy.hpp).
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/end2end_recorder.hpp"
#include "host_sim/eval/race.hpp"
#include "host_sim/eval/scene.hpp"
#include "host_sim/learn/dataset.hpp"
#include "host_sim/learn/model_file.hpp"
#include "host_sim/learn/trainer.hpp"
#include "host_sim/render/camera.hpp"
#include "host_sim/render/condition.hpp"
#include "host_sim/world/referee.hpp"
#include "host_sim/world/track.hpp"
#include "shared/nn/network_spec.hpp"
#include "tools/cfn/registry.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

namespace {

namespace fs = std::filesystem;
namespace ev = cfn::eval;
namespace learn = cfn::learn;
namespace spec = cfn::spec;

struct RecordArgs {
  std::string tracks = "host_sim/tracks/train";
  std::vector<std::string> pilots{"pid1", "pid2"};
  std::string condition = "grass";
  // The frame's single channel; flights of the trained model must see the same (cfn eval's
  // --camera-input has the same default).
  std::string camera_input = cfn::render::network_input_name(cfn::render::kShippedPerceptionInput);
  std::string out = "data/end2end.ds";
  std::string calib_out = "data/end2end_calib.ds";
  int calib_count = 64;
  double time_limit_s = 30.0;
  ev::End2EndRecorderOptions rec;
  std::string log_dir = "out/end2end";
  uint64_t seed = 1;
};

void run_record(const RecordArgs& a) {
  learn::Dataset data(static_cast<int>(spec::perception::c1.in_size()) + spec::kStateValues, spec::kStickValues);
  // Parsed before anything is flown: a wrong channel name is refused with no output written.
  cfn::render::CameraParams params;
  params.network_input = cfn::render::parse_network_input(a.camera_input);
  fs::create_directories(a.log_dir);
  for (const auto& file : cfn::world::resolve_track_files(a.tracks)) {
    const auto track = cfn::world::load_track(file);
    const cfn::world::Centerline centerline(track.points());
    const cfn::world::Referee referee(track, centerline);
    const cfn::render::Camera camera(ev::scene_of(track, centerline, referee.gates()), params,
                                     cfn::render::parse_condition(a.condition), a.seed + 1);
    for (const auto& pilot : a.pilots) {
      ev::End2EndRecorderOptions ro = a.rec;
      ro.seed = a.seed * 7919 + data.size();
      ev::End2EndRecorder rec(pilot, centerline, camera, ro, data);
      cfn::bridge::InProcessLink link;
      ev::RaceOptions o;
      o.track_file = file;
      o.pilot = pilot;
      o.condition = a.condition;
      o.camera = true;
      o.camera_input = params.network_input;
      o.out_dir = a.log_dir;
      o.run_name = track.name + "-" + pilot;
      o.time_limit_s = a.time_limit_s;
      o.time_limit_ends_race = true;
      o.seed = a.seed;
      o.show_progress = isatty(STDERR_FILENO) != 0;
      o.on_camera_frame = [&rec](const ev::CameraSample& s) { rec.add(s); };
      const auto r = ev::run_race(o, link);
      std::printf("%-36s %5.1f s sim, %5.1f s wall; %zu samples\n", o.run_name.c_str(),
                  r.finished ? r.time_s : a.time_limit_s, r.wall_s, data.size());
      std::fflush(stdout);
    }
  }
  if (data.empty()) throw std::runtime_error("cfn end2end record: no samples recorded");
  if (!fs::path(a.out).parent_path().empty()) fs::create_directories(fs::path(a.out).parent_path());
  learn::save_dataset(data, a.out);
  learn::Dataset calib(data.input_size(), data.target_size());
  const std::size_t n = std::min<std::size_t>(data.size(), static_cast<std::size_t>(a.calib_count));
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t r = k * data.size() / n;
    calib.append(std::vector<float>(data.input_row(r), data.input_row(r) + data.input_size()),
                 std::vector<float>(data.target_row(r), data.target_row(r) + data.target_size()));
  }
  learn::save_dataset(calib, a.calib_out);
  std::printf("wrote %s (%zu samples) and %s (%zu calibration rows)\n", a.out.c_str(), data.size(),
              a.calib_out.c_str(), calib.size());
}

struct TrainArgs {
  std::string data = "data/end2end.ds";
  std::string out = "data/end2end.cfnm";
  int epochs = 5;
  int batch = 32;
  float lr = 1e-3f;
  uint64_t seed = 1;
  double val_fraction = 0.1;
};

void run_train(const TrainArgs& a) {
  const learn::Dataset all = learn::load_dataset(a.data);
  learn::End2EndModel model = learn::make_end2end(spec::end2end::kTrunk, spec::end2end::kHead, a.seed);
  if (all.input_size() != model.frame_size() + spec::kStateValues || all.target_size() != model.output_size()) {
    throw std::runtime_error(a.data + ": samples have " + std::to_string(all.input_size()) + " inputs and " +
                             std::to_string(all.target_size()) + " targets, End2End takes " +
                             std::to_string(model.frame_size() + spec::kStateValues) + " and gives " +
                             std::to_string(model.output_size()));
  }
  const auto order = learn::shuffled_order(all.size(), a.seed);
  const std::size_t n_val = static_cast<std::size_t>(std::floor(a.val_fraction * static_cast<double>(all.size())));
  const std::vector<std::size_t> tr(order.begin(), order.end() - static_cast<long>(n_val));
  const std::vector<std::size_t> va(order.end() - static_cast<long>(n_val), order.end());
  learn::Dataset train(all.input_size(), all.target_size()), val(all.input_size(), all.target_size());
  if (!tr.empty()) train.append_rows(all.gather_inputs(tr), all.gather_targets(tr));
  if (!va.empty()) val.append_rows(all.gather_inputs(va), all.gather_targets(va));
  learn::TrainOptions o;
  o.epochs = a.epochs;
  o.batch = a.batch;
  o.lr = a.lr;
  o.seed = a.seed;
  std::printf("end2end: %zu training, %zu validation samples; %d epochs, batch %d, lr %g\n", train.size(), val.size(),
              a.epochs, a.batch, static_cast<double>(a.lr));
  std::fflush(stdout);
  learn::train_regression(model, train, val, o, [](const learn::EpochReport& r) {
    std::printf("epoch %3d  train loss %.6f  val loss %.6f\n", r.epoch + 1, static_cast<double>(r.train_loss),
                static_cast<double>(r.val_loss));
    std::fflush(stdout);
  });
  if (!fs::path(a.out).parent_path().empty()) fs::create_directories(fs::path(a.out).parent_path());
  learn::save_model(model, a.out);
  std::printf("wrote %s\n", a.out.c_str());
}

void register_end2end(CLI::App& app) {
  auto* e2e = app.add_subcommand("end2end", "the End2End baseline: record its dataset, train it");
  e2e->require_subcommand(1);
  auto r = std::make_shared<RecordArgs>();
  auto* rec = e2e->add_subcommand("record", "fly PID races with the camera: flown + perturbed views -> sticks");
  rec->add_option("--tracks", r->tracks, "track file or folder, or a comma-separated list of them")->capture_default_str();
  rec->add_option("--pilot", r->pilots, "PID pilots to imitate")->delimiter(',')->capture_default_str();
  rec->add_option("--condition", r->condition, "camera condition")->capture_default_str();
  rec->add_option("--camera-input", r->camera_input, "the frames' single channel: luma or red")
      ->capture_default_str();
  rec->add_option("--out", r->out, "dataset file")->capture_default_str();
  rec->add_option("--calib-out", r->calib_out, "calibration rows (a dataset file) for the int8 policy")
      ->capture_default_str();
  rec->add_option("--time-limit", r->time_limit_s, "seconds of flight per race")->capture_default_str();
  rec->add_option("--frame-stride", r->rec.frame_stride, "keep every n-th camera tick")->capture_default_str();
  rec->add_option("--perturbed", r->rec.perturbed_per_frame, "displaced views per kept tick")->capture_default_str();
  rec->add_option("--max-offset", r->rec.max_offset_m, "largest camera offset, sideways and up/down (m)")
      ->capture_default_str();
  rec->add_option("--max-yaw", r->rec.max_yaw_rad, "largest camera yaw offset (rad)")->capture_default_str();
  rec->add_option("--log-dir", r->log_dir, "flight logs of the recorded races")->capture_default_str();
  rec->add_option("--seed", r->seed, "seed (camera noise, displacements)")->capture_default_str();
  rec->callback([r] { run_record(*r); });

  auto t = std::make_shared<TrainArgs>();
  auto* tr = e2e->add_subcommand("train", "train End2End (Adam, L2) on a recorded dataset");
  tr->add_option("--data", t->data, "dataset file")->capture_default_str();
  tr->add_option("--out", t->out, "model file to write")->capture_default_str();
  tr->add_option("--epochs", t->epochs)->capture_default_str();
  tr->add_option("--batch", t->batch)->capture_default_str();
  tr->add_option("--lr", t->lr)->capture_default_str();
  tr->add_option("--seed", t->seed)->capture_default_str();
  tr->add_option("--val-fraction", t->val_fraction)->capture_default_str();
  tr->callback([t] { run_train(*t); });
}

const cfn::cli::Registrar registrar{&register_end2end};

}  // namespace
