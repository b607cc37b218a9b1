// `cfn dataset`: fly races with the camera on and record training sets (docs/training.md).
// `cfn train`: train the perception network or the CFN on such a set and save a model file.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <unistd.h>

#include "firmware/platform/posix/waypoint_filter_option.hpp"
#include "firmware/platform/posix/weights_file.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/dataset_recorder.hpp"
#include "host_sim/eval/pilot_gains.hpp"
#include "host_sim/eval/race.hpp"
#include "host_sim/learn/dataset.hpp"
#include "host_sim/learn/model_file.hpp"
#include "host_sim/learn/perception_architectures.hpp"
#include "host_sim/learn/perception_network.hpp"
#include "host_sim/learn/trainer.hpp"
#include "host_sim/learn/weight_average.hpp"
#include "shared/nn/network_spec.hpp"
#include "host_sim/eval/scene.hpp"
#include "host_sim/render/camera.hpp"
#include "host_sim/world/gate.hpp"
#include "host_sim/world/track.hpp"
#include "tools/cfn/camera_option.hpp"
#include "tools/cfn/physics_option.hpp"
#include "tools/cfn/registry.hpp"
#include "tools/export/exporter.hpp"
#include "tools/export/int8_reference.hpp"

namespace {

namespace fs = std::filesystem;
using namespace cfn;

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

struct DatasetArgs {
  std::string tracks = "host_sim/tracks/train";
  std::string pilots = "pid1,pid2";
  std::string conditions = "grass";
  std::string out = "data/perception.ds";
  std::string cfn_out;           // optional CFN dataset
  std::string calib_out;         // optional raw-frame calibration file (cfn export --calib)
  std::string cfn_calib_out;     // optional CFN calibration text file
  int calib_count = 256;
  double time_limit_s = 600.0;
  double filter_on_track_s = 0.0;
  int frame_stride = 1;
  int perturbed_views = 0;
  eval::ViewRanges view_ranges{};
  std::string log_dir = "out/dataset";
  uint64_t seed = 1;
  // The pilots fly on the firmware's perception waypoints (the labels stay ground truth): frames
  // of the states a perception-flown vehicle reaches, for retraining on them (docs/training.md).
  bool perception = false;
  std::string perception_model;  // run-time perception weights file; "" = compiled in
  std::string cfn_model;         // run-time CFN weights file for pilot cfn; "" = compiled in
  std::string pid1_gains, pid2_gains;  // pilot gain files over the firmware's gains; "" = the firmware's
  double waypoint_filter = sil::default_waypoint_filter_gain();  // 0 = off
  bool frames_on_track = false;  // perception frames only while on track (RecorderOptions)
  double frames_after_reset_s = 0.0;  // perception frames only this soon after a reset; 0 = all
  bool attitude_input = false;  // the attitude's bytes after each frame (RecorderOptions)
  // The frame's single channel: luma | red.
  std::string camera_input = render::network_input_name(render::kShippedPerceptionInput);
  double camera_uptilt_deg = render::kShippedCameraUptiltDeg;  // RaceOptions::camera_uptilt_deg
  int camera_supersample = render::kShippedSupersample;        // RaceOptions::camera_supersample
  eval::PhysicsStep physics = eval::kDefaultPhysics;   // RaceOptions::physics
  // The stored frames' camera tilt when another than the flight's (RecorderOptions::rerender_frames).
  std::optional<double> record_camera_uptilt_deg;
};

void run_dataset(const DatasetArgs& a) {
  eval::RecorderOptions ro;
  ro.filter_on_track_s = a.filter_on_track_s;
  ro.frame_stride = a.frame_stride;
  ro.perturbed_views = a.perturbed_views;
  ro.view_ranges = a.view_ranges;
  ro.view_seed = a.seed;
  ro.frames_on_track_only = a.frames_on_track;
  ro.frames_after_reset_s = a.frames_after_reset_s;
  ro.attitude_input = a.attitude_input;
  ro.rerender_frames = a.record_camera_uptilt_deg.has_value();
  const double views_uptilt_deg = a.record_camera_uptilt_deg.value_or(a.camera_uptilt_deg);
  if (a.attitude_input && !a.calib_out.empty())
    throw std::runtime_error("--calib-out writes the firmware network's frames, and --attitude-input records the attitude architecture's inputs");
  eval::DatasetRecorder rec(ro);
  const auto pilots = split_list(a.pilots), conditions = split_list(a.conditions);
  if (pilots.empty()) throw std::runtime_error("--pilot: no pilot given");
  if (conditions.empty()) throw std::runtime_error("--conditions: no condition given");
  fs::create_directories(a.log_dir);
  std::unique_ptr<nn::PerceptionStorage> perception_storage;
  node::Networks networks;
  networks.perception_filter = sil::waypoint_filter_of(a.waypoint_filter, a.perception);
  if (!a.perception_model.empty()) {
    if (!a.perception) throw std::runtime_error("--perception-model needs --perception");
    perception_storage = std::make_unique<nn::PerceptionStorage>();
    networks.perception = &sil::load_weights_file(a.perception_model, *perception_storage);
  }
  // Pilot cfn flies this CFN (e.g. cfn_flown exported with cfn export --blob-out): the frames a
  // faster, CFN-flown vehicle sees, for perception trained on its own flights.
  std::unique_ptr<nn::CfnStorage> cfn_storage;
  if (!a.cfn_model.empty()) {
    if (std::find(pilots.begin(), pilots.end(), "cfn") == pilots.end())
      throw std::runtime_error("--cfn-model is flown by pilot cfn, and --pilot does not name it");
    cfn_storage = std::make_unique<nn::CfnStorage>();
    networks.cfn = &sil::load_weights_file(a.cfn_model, *cfn_storage);
  }
  // --pid1-gains / --pid2-gains: the pilots fly these gains (a retuned pilot, docs/results.md).
  fc::Config config{};
  if (!a.pid1_gains.empty()) config.pilots.pid1 = eval::read_pilot_gains(a.pid1_gains, pilot::default_pid1_gains());
  if (!a.pid2_gains.empty()) config.pilots.pid2 = eval::read_pilot_gains(a.pid2_gains, pilot::default_pid2_gains());
  for (const auto& track : cfn::world::resolve_track_files(a.tracks))
    for (const auto& pilot : pilots)
      for (const auto& condition : conditions) {
        bridge::InProcessLink link(config, networks);
        eval::RaceOptions o;
        o.track_file = track;
        o.pilot = pilot;
        o.condition = condition;
        o.camera = true;
        o.perception = a.perception;
        o.camera_input = render::parse_network_input(a.camera_input);
        o.camera_uptilt_deg = a.camera_uptilt_deg;
        o.camera_supersample = a.camera_supersample;
        o.physics = a.physics;
        o.out_dir = a.log_dir;
        o.run_name = track.stem().string() + "-" + pilot + "-" + condition;
        o.time_limit_s = a.time_limit_s;
        o.time_limit_ends_race = true;
        o.seed = a.seed;
        o.show_progress = isatty(STDERR_FILENO) != 0;
        o.on_camera_frame = [&rec](const eval::CameraSample& s) { rec.add(s); };
        std::unique_ptr<eval::TrackViews> views;
        if (a.perturbed_views > 0 || ro.rerender_frames)
          views = std::make_unique<eval::TrackViews>(track, condition, a.seed, o.camera_input, views_uptilt_deg,
                                                     a.camera_supersample);
        rec.begin_run(views.get());
        const eval::RaceResult r = run_race(o, link);
        rec.end_run();
        rec.begin_run(nullptr);
        std::printf("%-40s %5.1f s sim, %5.1f s wall, %d/%d gates%s; totals: %zu frames, %zu cfn samples\n",
                    o.run_name.c_str(), r.finished ? r.time_s : a.time_limit_s, r.wall_s, r.gates_passed,
                    r.gates_total, r.finished ? "" : " (time limit)", rec.perception().size(), rec.cfn().size());
        std::fflush(stdout);
      }
  if (!fs::path(a.out).parent_path().empty()) fs::create_directories(fs::path(a.out).parent_path());
  learn::save_dataset(rec.perception(), a.out);
  std::printf("wrote %s (%zu perception samples: %d inputs, %d targets)\n", a.out.c_str(), rec.perception().size(),
              rec.perception().input_size(), rec.perception().target_size());
  if (!a.cfn_out.empty()) {
    learn::save_dataset(rec.cfn(), a.cfn_out);
    std::printf("wrote %s (%zu CFN samples, %zu dropped by the on-track filter)\n", a.cfn_out.c_str(),
                rec.cfn().size(), rec.dropped_cfn_samples());
  }
  if (!a.calib_out.empty()) {
    eval::write_calibration_frames(rec.perception(), static_cast<std::size_t>(a.calib_count), a.calib_out);
    std::printf("wrote %s (perception calibration frames)\n", a.calib_out.c_str());
  }
  if (!a.cfn_calib_out.empty()) {
    eval::write_calibration_inputs(rec.cfn(), static_cast<std::size_t>(a.calib_count), a.cfn_calib_out);
    std::printf("wrote %s (CFN calibration inputs)\n", a.cfn_calib_out.c_str());
  }
}

struct TrainArgs {
  std::string net;
  std::vector<std::string> data;  // one or more dataset files, concatenated in this order
  std::string init;               // optional: start from this model file's weights, not He init
  double dropout = 0.5;           // rate of the spec's dropout layers (the paper: 0.5)
  std::vector<std::string> val_data;  // optional: validation sets from other tracks (else --val-fraction)
  std::string epoch_models;  // optional: folder for every epoch's model file (epoch-N.cfnm)
  std::string out;
  int epochs = 10;
  int batch = 32;
  float lr = 0.0f;  // 0: the net's default (kPerceptionLr, kCfnLr)
  uint64_t seed = 1;
  double val_fraction = 0.1;
  bool keep_last = false;
  std::vector<double> loss_weights;  // empty: plain L2; else weighted L2, one weight per output
  std::string arch = "spec";         // perception only: learn::perception_architecture's name
};

// --loss-weights: one weight per output, or for perception one per waypoint (its x, y and z).
Eigen::VectorXf loss_weights_of(const TrainArgs& a, std::size_t outputs) {
  const std::size_t n = a.loss_weights.size();
  const bool perception = a.net == "perception";
  const bool per_waypoint = perception && n == static_cast<std::size_t>(spec::kWaypointCount);
  if (n != outputs && !per_waypoint)
    throw std::runtime_error("--loss-weights: " + std::to_string(n) + " weights, the " + a.net + " network has " +
                             std::to_string(outputs) + " outputs" +
                             (perception ? " (or give one per waypoint: " + std::to_string(spec::kWaypointCount) + ")"
                                         : std::string()));
  Eigen::VectorXf w(static_cast<Eigen::Index>(outputs));
  for (std::size_t j = 0; j < outputs; ++j) {
    const std::size_t k = per_waypoint ? j / 3 : j;  // the weight given for output j
    const double v = a.loss_weights[k];
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::runtime_error("--loss-weights: weight " + std::to_string(k + 1) + " is " + std::to_string(v) +
                               "; each must be positive and finite");
    w[static_cast<Eigen::Index>(j)] = static_cast<float>(v);
  }
  return w;
}

// The paper's recipe for perception (Adam 5e-4); the CFN trains well at 1e-3.
constexpr float kPerceptionLr = 5e-4f;
constexpr float kCfnLr = 1e-3f;

// Calls fn(w, predicted, truth) for every sample and waypoint index w with the float net's
// prediction and the label (body x, y, z, m), the net run in chunks of 256 samples, dropout off.
template <typename Net, typename Fn>
void for_each_waypoint_prediction(Net& model, const learn::Dataset& d, Fn&& fn) {
  for (std::size_t start = 0; start < d.size(); start += 256) {
    std::vector<std::size_t> rows;
    for (std::size_t i = start; i < std::min(d.size(), start + 256); ++i) rows.push_back(i);
    const Eigen::MatrixXf pred = model.forward(d.gather_inputs(rows), false);
    const Eigen::MatrixXf tgt = d.gather_targets(rows);
    for (Eigen::Index r = 0; r < pred.rows(); ++r)
      for (int w = 0; w < spec::kWaypointCount; ++w)
        fn(static_cast<std::size_t>(w), Eigen::Vector3f(pred.row(r).segment(3 * w, 3)),
           Eigen::Vector3f(tgt.row(r).segment(3 * w, 3)));
  }
}

// Calls fn(w, e) for every sample and waypoint index w with the float net's error
// e = predicted - true.
template <typename Net, typename Fn>
void for_each_waypoint_error(Net& model, const learn::Dataset& d, Fn&& fn) {
  for_each_waypoint_prediction(model, d, [&](std::size_t w, const Eigen::Vector3f& p, const Eigen::Vector3f& t) {
    fn(w, Eigen::Vector3f(p - t));
  });
}

// Per output (waypoint and axis), the sums that give the mean signed error and the gain: the
// least-squares slope of the prediction p on the truth t, cov(p, t) / var(t).
struct OutputMoments {
  // count and sums of p, t, t*t, p*t, and of the error p - t as the float net gives it
  double n = 0, p = 0, t = 0, tt = 0, pt = 0, e = 0;
  void add(float pv, float tv) {
    const double pd = pv, td = tv;
    n += 1, p += pd, t += td, tt += td * td, pt += pd * td, e += static_cast<double>(pv - tv);
  }
  double mean_p() const { return p / n; }
  double mean_t() const { return t / n; }
  double mean_error() const { return e / n; }
  double var_t() const { return tt / n - mean_t() * mean_t(); }
  double gain() const { return (pt / n - mean_p() * mean_t()) / var_t(); }
};
using WaypointMoments = std::array<OutputMoments, spec::kWaypointValues>;

// Adds waypoint w's prediction p and truth t (body x, y, z) to its three outputs' moments.
void add_waypoint(WaypointMoments& m, std::size_t w, const Eigen::Vector3f& p, const Eigen::Vector3f& t) {
  for (int c = 0; c < 3; ++c) m[3 * w + static_cast<std::size_t>(c)].add(p[c], t[c]);
}

void add_moments(learn::PerceptionNetwork& model, const learn::Dataset& d, WaypointMoments& m) {
  for_each_waypoint_prediction(model, d, [&](std::size_t w, const Eigen::Vector3f& p, const Eigen::Vector3f& t) {
    add_waypoint(m, w, p, t);
  });
}

// Mean Euclidean error (m) of each of the 5 predicted waypoints over a perception dataset.
std::array<double, spec::kWaypointCount> waypoint_errors(learn::PerceptionNetwork& model, const learn::Dataset& d) {
  std::array<double, spec::kWaypointCount> sum{};
  for_each_waypoint_error(model, d, [&](std::size_t w, const Eigen::Vector3f& e) { sum[w] += e.norm(); });
  for (double& v : sum) v /= static_cast<double>(std::max<std::size_t>(1, d.size()));
  return sum;
}

// Splits a dataset by a seeded shuffle: the first (1 - fraction) go to training.
void split(const learn::Dataset& all, double fraction, uint64_t seed, learn::Dataset& train, learn::Dataset& val) {
  const auto order = learn::shuffled_order(all.size(), seed);
  const std::size_t n_val = static_cast<std::size_t>(std::floor(fraction * static_cast<double>(all.size())));
  const std::vector<std::size_t> tr(order.begin(), order.end() - static_cast<long>(n_val));
  const std::vector<std::size_t> va(order.end() - static_cast<long>(n_val), order.end());
  train = all.subset(tr);
  val = all.subset(va);
}

// A perception dataset (uint8 64x48 frames, and the side inputs of `arch`), or an error naming the file.
learn::Dataset load_perception_dataset(const std::string& file,
                                       const learn::PerceptionArchitecture& arch = learn::perception_architecture("spec")) {
  learn::Dataset d = learn::load_dataset(file);
  if (d.input_encoding() != learn::InputEncoding::Unit8 || d.input_size() != arch.input_size())
    throw std::runtime_error(file + ": not a perception dataset of uint8 64x48 frames" +
                             (arch.side_inputs ? " with " + std::to_string(arch.side_inputs) + " side inputs" : std::string()) +
                             " (" + std::to_string(d.input_size()) + " inputs a sample, " + arch.network_name + " reads " +
                             std::to_string(arch.input_size()) + ")");
  return d;
}

// The spec's layers of --net perception or cfn.
std::vector<spec::Layer> layers_of_net(const std::string& net) {
  if (net == "perception") return {spec::perception::kLayers.begin(), spec::perception::kLayers.end()};
  if (net == "cfn") return {spec::cfn_net::kLayers.begin(), spec::cfn_net::kLayers.end()};
  throw std::runtime_error("--net must be perception or cfn");
}

// save_model into a folder that may not exist yet.
template <typename Net>
void save_model_creating_folder(const Net& model, const std::string& file) {
  if (!fs::path(file).parent_path().empty()) fs::create_directories(fs::path(file).parent_path());
  learn::save_model(model, file);
}

// A file named twice in one list (under two spellings of its path, say) would count twice,
// silently (a dataset's samples, an average's network): refused, naming the file and `why`. The
// same file is fs::equivalent, as for the track lists (world::resolve_track_files); a missing
// file is the loader's error.
void refuse_a_file_twice(const std::vector<std::string>& files, const char* option,
                         const char* why = "its samples would count twice") {
  for (std::size_t i = 0; i < files.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      std::error_code ec;
      if (fs::equivalent(files[j], files[i], ec)) {
        throw std::runtime_error(std::string(option) + " names " + files[j] + " twice" +
                                 (files[i] == files[j] ? "" : " (also as " + files[i] + ")") + ": " + why);
      }
    }
  }
}

// The training of run_train, for a perception network of any architecture or the CFN: the
// validation split, the epochs with their progress lines, the best-validation checkpoint, and
// (perception) the validation waypoint errors.
template <typename Net>
void train_network(const TrainArgs& a, Net& model, learn::Dataset all, const std::string& network_name) {
  const std::string data_name = a.data.front();
  model.set_dropout_rate(a.dropout);
  if (all.input_size() != model.input_size() || all.target_size() != model.output_size()) {
    throw std::runtime_error(data_name + ": samples have " + std::to_string(all.input_size()) + " inputs and " +
                             std::to_string(all.target_size()) + " targets, the " + a.net + " network takes " +
                             std::to_string(model.input_size()) + " and gives " + std::to_string(model.output_size()));
  }
  learn::Dataset train, val;
  if (!a.val_data.empty()) {
    // Validation on other tracks (60 Hz neighbours are near copies: a random split flatters).
    val = learn::load_dataset(a.val_data.front());
    for (std::size_t i = 1; i < a.val_data.size(); ++i) val.append(learn::load_dataset(a.val_data[i]));
    if (val.input_size() != all.input_size() || val.target_size() != all.target_size())
      throw std::runtime_error(a.val_data.front() + ": samples have " + std::to_string(val.input_size()) + " inputs and " +
                               std::to_string(val.target_size()) + " targets, " + data_name + " has " +
                               std::to_string(all.input_size()) + " and " + std::to_string(all.target_size()));
    train = std::move(all);
  } else {
    split(all, a.val_fraction, a.seed, train, val);
    all = learn::Dataset();
  }
  if (train.empty()) throw std::runtime_error(data_name + ": no training samples left after the validation split");
  learn::TrainOptions o;
  o.epochs = a.epochs;
  o.batch = a.batch;
  o.lr = a.lr > 0.0f ? a.lr : (a.net == "perception" ? kPerceptionLr : kCfnLr);
  o.seed = a.seed;
  o.keep_best_validation = !a.keep_last && !val.empty();
  if (!a.loss_weights.empty()) {
    o.loss = learn::LossKind::WeightedL2;
    o.weights = loss_weights_of(a, static_cast<std::size_t>(model.output_size()));
  }
  std::printf("%s: %zu training, %zu validation samples; %d epochs, batch %d, lr %g, dropout %g, seed %llu, keep %s\n",
              network_name.c_str(), train.size(), val.size(), a.epochs, a.batch, static_cast<double>(o.lr), a.dropout,
              static_cast<unsigned long long>(a.seed), o.keep_best_validation ? "best validation" : "last epoch");
  if (!a.init.empty()) std::printf("starting from %s\n", a.init.c_str());
  if (o.loss == learn::LossKind::WeightedL2) {
    std::printf("loss: weighted L2, weights");
    for (Eigen::Index j = 0; j < o.weights.size(); ++j) std::printf(" %g", static_cast<double>(o.weights[j]));
    std::printf("\n");
  }
  std::fflush(stdout);
  // One plain line per epoch (train_regression reports per epoch only), so logs stay readable.
  const auto t0 = std::chrono::steady_clock::now();
  if (!fs::path(a.out).parent_path().empty()) fs::create_directories(fs::path(a.out).parent_path());
  float best_val = std::numeric_limits<float>::infinity();
  const learn::TrainReport rep = learn::train_regression(model, train, val, o, [&](const learn::EpochReport& r) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // With the best-validation checkpoint, the file always holds the best epoch so far (the
    // model is at this epoch's parameters here), so a long run can be stopped and still used.
    const bool saved = o.keep_best_validation && r.val_loss < best_val;
    if (saved) {
      best_val = r.val_loss;
      learn::save_model(model, a.out);
    }
    if (!a.epoch_models.empty()) {
      fs::create_directories(a.epoch_models);
      learn::save_model(model, fs::path(a.epoch_models) / ("epoch-" + std::to_string(r.epoch + 1) + ".cfnm"));
    }
    std::printf("epoch %3d  train loss %.6f  val loss %.6f  (%.0f s)%s\n", r.epoch + 1,
                static_cast<double>(r.train_loss), static_cast<double>(r.val_loss), s,
                saved ? "  best so far, saved" : "");
    std::fflush(stdout);
  });
  if (rep.best_epoch >= 0) std::printf("kept epoch %d (lowest validation loss)\n", rep.best_epoch + 1);
  if constexpr (std::is_same_v<Net, learn::PerceptionNetwork>) {
    if (!val.empty()) {
      const auto e = waypoint_errors(model, val);
      std::printf("validation waypoint error (m):");
      for (double v : e) std::printf(" %.3f", v);
      std::printf("\n");
    }
  }
  save_model_creating_folder(model, a.out);
  std::printf("wrote %s\n", a.out.c_str());
}

void run_train(const TrainArgs& a) {
  if (a.net != "perception" && a.net != "cfn") throw std::runtime_error("--net '" + a.net + "': expected perception or cfn");
  if (!(a.val_fraction >= 0.0 && a.val_fraction < 1.0)) throw std::runtime_error("--val-fraction must be in [0, 1)");
  if (a.data.empty()) throw std::runtime_error("--data: no dataset given");
  refuse_a_file_twice(a.data, "--data");
  refuse_a_file_twice(a.val_data, "--val-data");
  learn::Dataset all = learn::load_dataset(a.data.front());
  for (std::size_t i = 1; i < a.data.size(); ++i) {
    const learn::Dataset more = learn::load_dataset(a.data[i]);
    if (more.input_size() != all.input_size() || more.target_size() != all.target_size() ||
        more.input_encoding() != all.input_encoding())
      throw std::runtime_error(a.data[i] + ": samples of another shape or encoding than " + a.data.front());
    all.append(more);
  }
  const bool perception = a.net == "perception";
  if (!perception && a.arch != "spec") throw std::runtime_error("--arch: only the perception network has other architectures");
  const learn::PerceptionArchitecture arch = learn::perception_architecture(a.arch);
  if (perception) {
    learn::PerceptionNetwork model = !a.init.empty() ? learn::PerceptionNetwork::load(a.init, arch)
                                                     : learn::PerceptionNetwork::make(arch, a.seed);
    train_network(a, model, std::move(all), arch.network_name);
  } else {
    learn::Model model = !a.init.empty() ? learn::load_model(a.init, spec::cfn_net::kLayers, "cfn")
                                         : learn::make_model(spec::cfn_net::kLayers, a.seed, "cfn");
    train_network(a, model, std::move(all), a.net);
  }
}

struct AverageArgs {
  std::string net;
  std::vector<std::string> models;
  std::string out;
};

// `cfn average`: the uniform mean of the weights of networks fine-tuned from one start with
// different seeds (learn::uniform_average, a model soup), written as one model file. Every file
// is checked against the net's spec before anything is written.
void run_average(const AverageArgs& a) {
  const std::vector<spec::Layer> spec_layers = layers_of_net(a.net);
  if (a.models.size() < 2) throw std::runtime_error("--models: name at least two model files to average");
  refuse_a_file_twice(a.models, "--models", "its network would count twice in the mean");
  std::vector<learn::NetworkWeights> networks;
  for (const std::string& file : a.models) networks.push_back(learn::read_model_file(file, spec_layers, a.net));
  save_model_creating_folder(learn::Model::from_weights(learn::uniform_average(networks), spec_layers), a.out);
  std::printf("wrote %s (the mean of %zu %s networks)\n", a.out.c_str(), a.models.size(), a.net.c_str());
}

struct DebiasArgs {
  std::string model, out;
  std::vector<std::string> data;
  bool unit_gain = false;
  std::string arch = "spec";  // learn::perception_architecture's name
};

// `cfn debias`: the perception model with its output layer's biases moved by the float net's
// mean signed error (predicted - true, per waypoint and axis) on held-out datasets, so that on
// those sets the mean signed error is zero. The output layer is linear, so this shifts every
// prediction by the same 15 offsets and changes nothing else. A network's constant offset (a
// few tenths of a metre in height, say) is a bias a pilot follows while noise averages out.
// With unit_gain each output is also scaled about its mean by 1 / gain, so that on those sets
// the slope of prediction on truth is 1: p' = mean(t) + (p - mean(p)) / gain, that is the
// output row's weights divided by the gain and its bias moved to match. An L2 network's gain
// is below 1 where it is unsure (a climb seen as flatter); this trades that shrinkage, which
// a pilot follows through a whole manoeuvre, for larger noise.
// The sets must not be the test tracks: they choose the offsets (and gains).
void run_debias(const DebiasArgs& a) {
  refuse_a_file_twice(a.data, "--data");
  const learn::PerceptionArchitecture arch = learn::perception_architecture(a.arch);
  learn::PerceptionNetwork model = learn::PerceptionNetwork::load(a.model, arch);
  WaypointMoments m{};
  for (const std::string& file : a.data) add_moments(model, load_perception_dataset(file, arch), m);
  if (m[0].n == 0) throw std::runtime_error("--data: the datasets hold no sample");
  learn::NetworkWeights w = model.weights();
  learn::LayerWeights& out = w.layers.back();
  if (out.relu || out.bias.size() != m.size())
    throw std::logic_error("cfn debias: the perception spec's output layer is no longer linear with 15 outputs");
  // The gains are checked before anything is printed or changed.
  std::array<double, spec::kWaypointValues> gains{};
  gains.fill(1.0);
  for (std::size_t k = 0; a.unit_gain && k < m.size(); ++k) {
    const std::string where = "--unit-gain: wp" + std::to_string(k / 3 + 1) + " " + std::string(1, "xyz"[k % 3]);
    if (!(m[k].var_t() > 1e-6)) throw std::runtime_error(where + " hardly varies on --data, so its gain cannot be measured");
    gains[k] = m[k].gain();
    if (!(gains[k] > 0.2 && gains[k] < 5))
      throw std::runtime_error(where + " has gain " + std::to_string(gains[k]) + " on --data (outside 0.2-5): not a scale to undo");
  }
  const std::size_t inputs = out.weights.size() / out.bias.size();
  for (std::size_t k = 0; k < m.size(); ++k) {
    const double b = out.bias[k], g = gains[k];
    // Without the gain, the bias moves by the mean error exactly as before --unit-gain existed,
    // so the recipe's debiased model keeps its bytes (g = 1 below rounds differently).
    if (!a.unit_gain) {
      out.bias[k] = static_cast<float>(b - m[k].mean_error());
      continue;
    }
    // p' = (p - mean p) / g + mean t, with p = W h + b: W' = W / g, b' = (b - mean p) / g + mean t.
    for (std::size_t i = 0; i < inputs; ++i)
      out.weights[k * inputs + i] = static_cast<float>(static_cast<double>(out.weights[k * inputs + i]) / g);
    out.bias[k] = static_cast<float>((b - m[k].mean_p()) / g + m[k].mean_t());
  }
  std::printf("mean signed error removed (m), %.0f samples: waypoint | x y z%s\n", m[0].n,
              a.unit_gain ? " | gain divided out x y z" : "");
  for (int wp = 0; wp < spec::kWaypointCount; ++wp) {
    const std::size_t k = 3 * static_cast<std::size_t>(wp);
    std::printf("  wp%d | %+.4f %+.4f %+.4f", wp + 1, m[k].mean_error(), m[k + 1].mean_error(), m[k + 2].mean_error());
    if (a.unit_gain) std::printf(" | %.4f %.4f %.4f", gains[k], gains[k + 1], gains[k + 2]);
    std::printf("\n");
  }
  save_model_creating_folder(learn::PerceptionNetwork::from_weights(w, arch), a.out);
  std::printf("wrote %s\n", a.out.c_str());
}

struct ErrorArgs {
  std::string model, calib;
  std::string arch = "spec";
  std::vector<std::string> data;
  int every = 1;
  bool detail = false;
  double camera_uptilt_deg = render::kShippedCameraUptiltDeg;  // for --detail's in-view split
};

// --detail: per waypoint the float net's mean signed error along body x, y, z (a bias shows
// here, and in closed loop a bias steers where noise averages out), the median and 90th
// percentile of the Euclidean error (outliers against a broad error), and per axis the gain:
// the least-squares slope of the prediction on the truth, cov(p, t) / var(t). A gain below 1
// means the net shrinks that coordinate towards its mean (a turn seen as gentler, a climb as
// flatter); unlike an offset, this error grows with the manoeuvre.
void print_error_detail(learn::PerceptionNetwork& model, const learn::Dataset& d, const std::string& name,
                        double camera_uptilt_deg) {
  WaypointMoments m{};
  std::array<std::vector<double>, spec::kWaypointCount> err;
  // In view: the true waypoint projects into the image of the camera the frames were recorded
  // with (the shipped one unless --camera-uptilt says otherwise).
  struct Split {
    double n = 0, e = 0;
  };
  std::array<std::array<Split, 2>, spec::kWaypointCount> by_view{};  // [w][0 = out of view, 1 = in view]
  render::CameraParams camera{};
  camera.uptilt_deg = camera_uptilt_deg;
  // |bearing| of the true waypoint from the body's x axis, deg: how far the vehicle points away from it.
  std::array<std::vector<double>, spec::kWaypointCount> bearing;
  // By |bearing| bin: the error, and the lateral error towards the side the waypoint is on,
  // sign(t_y) (p_y - t_y): < 0 means the net places it nearer the body's x axis than it is (a
  // turn read as gentler), the error that grows with the manoeuvre.
  constexpr std::array<double, 4> kBinEdgesDeg{5.0, 15.0, 30.0, 1e9};
  struct Bin {
    double n = 0, e = 0, outward = 0;
  };
  std::array<std::array<Bin, kBinEdgesDeg.size()>, spec::kWaypointCount> by_bearing{};
  for_each_waypoint_prediction(model, d, [&](std::size_t w, const Eigen::Vector3f& p, const Eigen::Vector3f& t) {
    add_waypoint(m, w, p, t);
    const double e = (p - t).norm();
    err[w].push_back(e);
    Split& s = by_view[w][render::in_image(camera, render::project_body_point(camera, t.cast<double>())) ? 1 : 0];
    s.n += 1, s.e += e;
    const double b = std::abs(std::atan2(static_cast<double>(t.y()), static_cast<double>(t.x()))) * 180.0 / M_PI;
    bearing[w].push_back(b);
    std::size_t bin = 0;
    while (b >= kBinEdgesDeg[bin]) ++bin;  // the last edge is above any bearing
    Bin& k = by_bearing[w][bin];
    k.n += 1, k.e += e;
    k.outward += (t.y() >= 0.0f ? 1.0 : -1.0) * static_cast<double>(p.y() - t.y());
  });
  std::printf("%s (float): waypoint | mean signed error x, y, z (m) | median | 90th percentile | gain x, y, z\n",
              name.c_str());
  for (int w = 0; w < spec::kWaypointCount; ++w) {
    auto& e = err[static_cast<std::size_t>(w)];
    std::sort(e.begin(), e.end());
    const OutputMoments* k = &m[3 * static_cast<std::size_t>(w)];
    const bool any = k[0].n > 0;
    std::printf("  wp%d | %+.3f %+.3f %+.3f | %.3f | %.3f |", w + 1, any ? k[0].mean_error() : 0.0,
                any ? k[1].mean_error() : 0.0, any ? k[2].mean_error() : 0.0, e.empty() ? 0.0 : e[e.size() / 2],
                e.empty() ? 0.0 : e[e.size() * 9 / 10]);
    for (int c = 0; c < 3; ++c) {
      if (any && k[c].var_t() > 1e-12) std::printf(" %.3f", k[c].gain());
      else std::printf(" -");
    }
    std::printf("\n");
  }
  std::printf("%s (float): waypoint | |bearing| from body x, median and 90th percentile (deg) | share of frames"
              " whose true waypoint is outside the camera's image | mean error in view | out of view (m)\n",
              name.c_str());
  for (int w = 0; w < spec::kWaypointCount; ++w) {
    const auto& v = by_view[static_cast<std::size_t>(w)];
    auto& b = bearing[static_cast<std::size_t>(w)];
    std::sort(b.begin(), b.end());
    const double n = v[0].n + v[1].n;
    std::printf("  wp%d | %.1f %.1f | %.1f %% | %.3f | ", w + 1, b.empty() ? 0.0 : b[b.size() / 2],
                b.empty() ? 0.0 : b[b.size() * 9 / 10], n > 0 ? 100.0 * v[0].n / n : 0.0, v[1].n > 0 ? v[1].e / v[1].n : 0.0);
    if (v[0].n > 0) std::printf("%.3f\n", v[0].e / v[0].n);
    else std::printf("-\n");
  }
  std::printf("%s (float): waypoint | by |bearing| 0-5, 5-15, 15-30, over 30 deg: share of frames, mean error (m),"
              " mean lateral error towards the waypoint's side (m; < 0: read nearer the body's x axis)\n",
              name.c_str());
  for (int w = 0; w < spec::kWaypointCount; ++w) {
    const auto& bins = by_bearing[static_cast<std::size_t>(w)];
    double n = 0;
    for (const Bin& k : bins) n += k.n;
    std::printf("  wp%d", w + 1);
    for (const Bin& k : bins) {
      if (k.n > 0) std::printf(" | %.1f %% %.3f %+.3f", 100.0 * k.n / n, k.e / k.n, k.outward / k.n);
      else std::printf(" | 0.0 %% - -");
    }
    std::printf("\n");
  }
}

// `cfn perception-error`: mean waypoint error (m) per waypoint index of a trained perception
// model on perception datasets, float and int8 (the exporter's quantization, run through the
// integer reference that the firmware kernels match bit for bit).
// Another architecture than the spec's (--arch) has float rows only: the firmware cannot run it.
void run_perception_error(const ErrorArgs& a) {
  const learn::PerceptionArchitecture arch = learn::perception_architecture(a.arch);
  learn::PerceptionNetwork model = learn::PerceptionNetwork::load(a.model, arch);
  if (arch.in_firmware && a.calib.empty()) throw std::runtime_error("--calib: required for the int8 rows");
  if (!arch.in_firmware && !a.calib.empty())
    throw std::runtime_error("--calib: --arch " + a.arch + " is not the firmware's network, so it has no int8 rows");
  const exporter::QuantizedNetwork q =
      arch.in_firmware ? exporter::quantize_for_firmware(
                             exporter::NetId::Perception, exporter::load_model_weights(exporter::NetId::Perception, a.model),
                             exporter::load_calibration(exporter::NetId::Perception, a.calib))
                       : exporter::QuantizedNetwork{};
  std::printf("| data | samples | net | wp1 | wp2 | wp3 | wp4 | wp5 | mean |\n|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& file : a.data) {
    const learn::Dataset all = load_perception_dataset(file, arch);
    std::vector<std::size_t> rows;
    for (std::size_t i = 0; i < all.size(); i += static_cast<std::size_t>(a.every)) rows.push_back(i);
    const learn::Dataset d = all.subset(rows);
    const auto fe = waypoint_errors(model, d);
    std::array<double, spec::kWaypointCount> ie{};
    for (std::size_t i = 0; arch.in_firmware && i < d.size(); ++i) {
      std::vector<int8_t> in(static_cast<std::size_t>(d.input_size()));
      for (int j = 0; j < d.input_size(); ++j) in[static_cast<std::size_t>(j)] = static_cast<int8_t>(d.input_bytes(i)[j] - 128);
      const std::vector<double> y = exporter::dequantize_output(q, exporter::reference_network(q, in));
      for (int w = 0; w < spec::kWaypointCount; ++w) {
        double s = 0;
        for (int c = 0; c < 3; ++c) {
          const double e = y[static_cast<std::size_t>(3 * w + c)] - d.target_row(i)[3 * w + c];
          s += e * e;
        }
        ie[static_cast<std::size_t>(w)] += std::sqrt(s);
      }
    }
    for (double& v : ie) v /= static_cast<double>(std::max<std::size_t>(1, d.size()));
    auto row = [&](const char* net, const std::array<double, spec::kWaypointCount>& e) {
      double m = 0;
      std::printf("| %s | %zu | %s |", fs::path(file).stem().c_str(), d.size(), net);
      for (double v : e) std::printf(" %.3f |", v), m += v;
      std::printf(" %.3f |\n", m / spec::kWaypointCount);
    };
    row("float", fe);
    if (arch.in_firmware) row("int8", ie);
    if (a.detail) print_error_detail(model, d, fs::path(file).stem().string(), a.camera_uptilt_deg);
    std::fflush(stdout);
  }
}

// A single-channel camera input as a mix of the colour channels: clamp(r R + g G + b B + offset).
struct ChannelMix {
  const char* name;
  double r, g, b, offset;
};
constexpr ChannelMix kMixes[] = {
    {"luma (BT.601, today)", 0.299, 0.587, 0.114, 0.0},
    {"red", 1.0, 0.0, 0.0, 0.0},
    {"(R - B) / 2 + 128", 0.5, 0.0, -0.5, 127.5},
    {"R / 2 - G / 4 - B / 4 + 128", 0.5, -0.25, -0.25, 127.5},
    {"luma / 2 + (R - B) / 4 + 64", 0.5 * 0.299 + 0.25, 0.5 * 0.587, 0.5 * 0.114 - 0.25, 63.75},
};

// `cfn input-contrast`: how strongly each candidate input shows the gates and poles. For each
// condition, views along the test tracks are rendered in colour with and without the gates and
// markers; the pixels the course changes (any channel by more than 8) are the course's, and
// the contrast of a mix is the mean |mix(with) - mix(without)| over them, in levels of 255.
void run_input_contrast(const std::string& tracks, int views_per_track) {
  std::printf("| condition |");
  for (const ChannelMix& m : kMixes) std::printf(" %s |", m.name);
  std::printf("\n|---|");
  for (std::size_t i = 0; i < std::size(kMixes); ++i) std::printf("---|");
  std::printf("\n");
  std::vector<double> worst(std::size(kMixes), 1e9);
  for (render::Condition c : render::kAllConditions) {
    std::vector<double> sum(std::size(kMixes), 0.0);
    std::size_t pixels = 0;
    for (const auto& track_file : cfn::world::resolve_track_files(tracks)) {
      const world::Track track = world::load_track(track_file);
      const world::Centerline cl(track.points());
      const render::Scene with = eval::scene_of(track, cl, world::make_gates(track, cl));
      render::Scene without = with;
      without.gates.clear();
      without.left_markers.clear();
      without.right_markers.clear();
      const render::Camera a(with, render::CameraParams{}, c, 1), b(without, render::CameraParams{}, c, 1);
      for (int k = 0; k < views_per_track; ++k) {
        const double s = cl.length() * (k + 0.5) / views_per_track;
        const Eigen::Vector3d p = cl.position(s);
        const Eigen::Quaterniond q(Eigen::AngleAxisd(world::heading_yaw_rad(cl.tangent(s)), Eigen::Vector3d::UnitZ()));
        const cv::Mat ca = a.render_color(p, q, 1.0), cb = b.render_color(p, q, 1.0);
        for (int y = 0; y < ca.rows; ++y)
          for (int x = 0; x < ca.cols; ++x) {
            const cv::Vec3b u = ca.at<cv::Vec3b>(y, x), v = cb.at<cv::Vec3b>(y, x);
            if (std::max({std::abs(u[0] - v[0]), std::abs(u[1] - v[1]), std::abs(u[2] - v[2])}) <= 8) continue;
            ++pixels;
            for (std::size_t m = 0; m < std::size(kMixes); ++m) {
              auto mix = [&](const cv::Vec3b& px) {  // BGR
                return std::clamp(kMixes[m].r * px[2] + kMixes[m].g * px[1] + kMixes[m].b * px[0] + kMixes[m].offset, 0.0, 255.0);
              };
              sum[m] += std::abs(mix(u) - mix(v));
            }
          }
      }
    }
    std::printf("| %s |", std::string(render::condition_name(c)).c_str());
    for (std::size_t m = 0; m < std::size(kMixes); ++m) {
      const double v = pixels ? sum[m] / static_cast<double>(pixels) : 0.0;
      worst[m] = std::min(worst[m], v);
      std::printf(" %.1f |", v);
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  std::printf("| worst condition |");
  for (double w : worst) std::printf(" %.1f |", w);
  std::printf("\n");
}

void register_train_commands(CLI::App& app) {
  auto ic_tracks = std::make_shared<std::string>("host_sim/tracks/test");
  auto ic_views = std::make_shared<int>(6);
  auto* ic = app.add_subcommand("input-contrast", "gate/pole contrast of candidate single-channel camera inputs");
  ic->add_option("--tracks", *ic_tracks, "track file or folder, or a comma-separated list of them");
  ic->add_option("--views", *ic_views, "views per track")->check(CLI::PositiveNumber);
  ic->callback([ic_tracks, ic_views] { run_input_contrast(*ic_tracks, *ic_views); });

  auto av = std::make_shared<AverageArgs>();
  auto* ave = app.add_subcommand("average",
                                 "the uniform mean of the weights of networks fine-tuned from one start (a model soup)");
  ave->add_option("--net", av->net, "perception | cfn")->required();
  ave->add_option("--models", av->models, "model files (.cfnm), comma-separated, at least two")->delimiter(',')->required();
  ave->add_option("--out", av->out, "model file to write (.cfnm)")->required();
  ave->callback([av] { run_average(*av); });

  auto db = std::make_shared<DebiasArgs>();
  auto* dbc = app.add_subcommand("debias",
                                 "a perception model without its mean signed waypoint error on held-out datasets");
  dbc->add_option("--model", db->model, "perception model file (.cfnm)")->required();
  dbc->add_option("--data", db->data, "held-out perception datasets (comma-separated), never the test tracks")
      ->delimiter(',')->required();
  dbc->add_option("--out", db->out, "model file to write (.cfnm)")->required();
  dbc->add_flag("--unit-gain", db->unit_gain,
                "also scale each output about its mean so that on --data the slope of prediction on truth is 1");
  dbc->add_option("--arch", db->arch, "the model's architecture: spec (the firmware's, default) | wide-trunk | attitude");
  dbc->callback([db] { run_debias(*db); });

  auto ea = std::make_shared<ErrorArgs>();
  auto* pe = app.add_subcommand("perception-error",
                                "waypoint error (m) per waypoint index of a perception model, float and int8");
  pe->add_option("--model", ea->model, "perception model file (.cfnm)")->required();
  pe->add_option("--calib", ea->calib, "calibration frames for the int8 quantization (the spec's network only)");
  pe->add_option("--arch", ea->arch, "the model's architecture: spec (the firmware's, default) | wide-trunk | attitude (float only)");
  pe->add_option("--data", ea->data, "perception datasets (comma-separated)")->delimiter(',')->required();
  pe->add_option("--every", ea->every, "use every n-th sample")->check(CLI::PositiveNumber);
  pe->add_flag("--detail", ea->detail, "also per waypoint: mean signed error x, y, z, median, 90th percentile");
  cli::add_camera_uptilt_option(*pe, ea->camera_uptilt_deg);  // --detail's in-view split
  pe->callback([ea] { run_perception_error(*ea); });

  auto cf_data = std::make_shared<std::string>(), cf_out = std::make_shared<std::string>();
  auto cf_count = std::make_shared<int>(256);
  auto* cf = app.add_subcommand("calib-frames",
                                "write calibration frames (cfn export --calib) evenly spread over a perception dataset");
  cf->add_option("--data", *cf_data, "perception dataset (cfn dataset)")->required();
  cf->add_option("--out", *cf_out, "raw uint8 64x48 frames, back to back")->required();
  cf->add_option("--count", *cf_count, "frames to write")->check(CLI::PositiveNumber);
  cf->callback([cf_data, cf_out, cf_count] {
    const learn::Dataset d = load_perception_dataset(*cf_data);
    eval::write_calibration_frames(d, static_cast<std::size_t>(*cf_count), *cf_out);
    std::printf("wrote %s (%zu of %zu frames)\n", cf_out->c_str(), std::min<std::size_t>(d.size(), static_cast<std::size_t>(*cf_count)), d.size());
  });

  auto d = std::make_shared<DatasetArgs>();
  auto* ds = app.add_subcommand("dataset", "fly races with the camera on and record training sets");
  ds->add_option("--tracks", d->tracks, "track file or folder, or a comma-separated list of them");
  ds->add_option("--pilot", d->pilots, "comma-separated pilots (pid1, pid2, cfn)");
  ds->add_option("--conditions", d->conditions, "comma-separated camera conditions");
  ds->add_option("--pid1-gains", d->pid1_gains, "pilot pid1 flies these gains, over the firmware's (host_sim/eval/pilot_gains.hpp)");
  ds->add_option("--pid2-gains", d->pid2_gains, "pilot pid2 flies these gains, over the firmware's");
  ds->add_option("--out", d->out, "perception dataset (frame/255 -> 15 waypoint values)");
  ds->add_option("--cfn-out", d->cfn_out, "also write the CFN dataset (15 waypoints + 5 state -> TAER)");
  ds->add_option("--calib-out", d->calib_out, "also write raw frames for `cfn export --net perception --calib`");
  ds->add_option("--cfn-calib-out", d->cfn_calib_out, "also write CFN inputs for `cfn export --net cfn --calib`");
  ds->add_option("--calib-count", d->calib_count, "calibration inputs to write (evenly spread)")->check(CLI::PositiveNumber);
  ds->add_option("--time-limit", d->time_limit_s, "seconds of flight per race at most")->check(CLI::PositiveNumber);
  ds->add_option("--filter-on-track", d->filter_on_track_s, "keep only CFN stretches that stayed on track this long (s)");
  ds->add_option("--frame-stride", d->frame_stride, "keep every n-th camera frame")->check(CLI::PositiveNumber);
  ds->add_option("--perturbed-views", d->perturbed_views,
                 "perception: perturbed views of each kept frame (camera displaced sideways, up/down, in yaw)")
      ->check(CLI::NonNegativeNumber);
  ds->add_option("--view-lateral", d->view_ranges.lateral_m, "perturbed views: lateral offset range +-m");
  ds->add_option("--view-height", d->view_ranges.height_m, "perturbed views: height offset range +-m");
  ds->add_option("--view-yaw", d->view_ranges.yaw_deg, "perturbed views: yaw offset range +-deg");
  ds->add_option("--log-dir", d->log_dir, "flight logs of the recorded races");
  ds->add_option("--seed", d->seed, "race seed (camera noise)");
  ds->add_flag("--perception", d->perception,
               "the pilots fly on the firmware's perception waypoints (labels stay ground truth)");
  cli::add_camera_uptilt_option(*ds, d->camera_uptilt_deg);
  cli::add_camera_supersample_option(*ds, d->camera_supersample);
  cli::add_physics_option(*ds, d->physics);
  ds->add_option("--record-camera-uptilt", d->record_camera_uptilt_deg,
                 "store the frames (and perturbed views) of a camera at this up-tilt, deg, rendered at the flight's poses, "
                 "while the flight's camera (the one --perception flies on) stays at --camera-uptilt")
      ->check(cli::camera_uptilt_range());
  ds->add_option("--camera-input", d->camera_input,
                 "the frames' single channel: luma or red (red is the shipped perception network's; docs/training.md, \"The input\")");
  ds->add_flag("--frames-on-track", d->frames_on_track,
               "perception frames only while the vehicle is inside the corridor (for --perception flights)");
  ds->add_flag("--attitude-input", d->attitude_input,
               "after each perception frame, the vehicle's attitude as 3 bytes (the up direction in the body frame): "
               "the data of train --arch attitude, an experiment the firmware cannot run");
  ds->add_option("--frames-after-reset", d->frames_after_reset_s,
                 "perception frames only if taken less than this many seconds after a reset at a missed gate (0: all)")
      ->check(CLI::NonNegativeNumber);
  ds->add_option("--perception-model", d->perception_model,
                 "with --perception: this run-time perception weights file (cfn export --blob-out)");
  ds->add_option("--cfn-model", d->cfn_model,
                 "pilot cfn flies this run-time CFN weights file (cfn export --net cfn --blob-out), not the compiled-in one");
  sil::add_waypoint_filter_option(*ds, d->waypoint_filter);
  ds->callback([d] { run_dataset(*d); });

  auto t = std::make_shared<TrainArgs>();
  auto* tr = app.add_subcommand("train", "train the perception network or the CFN and save a model file");
  tr->add_option("--net", t->net, "perception | cfn")->required();
  tr->add_option("--data", t->data, "dataset file(s) (cfn dataset), comma-separated: concatenated")
      ->delimiter(',')->required();
  tr->add_option("--init", t->init, "start from this model file's weights (fine-tuning) instead of a fresh init");
  tr->add_option("--val-data", t->val_data,
                 "validation dataset(s) (e.g. the test tracks), comma-separated; else --val-fraction of --data")
      ->delimiter(',');
  tr->add_option("--epoch-models", t->epoch_models, "also write every epoch's model to this folder (epoch-N.cfnm)");
  tr->add_option("--out", t->out, "model file to write (.cfnm)")->required();
  tr->add_option("--epochs", t->epochs)->check(CLI::PositiveNumber);
  tr->add_option("--batch", t->batch)->check(CLI::PositiveNumber);
  tr->add_option("--lr", t->lr, "Adam learning rate (default: perception 5e-4, cfn 1e-3)")->check(CLI::PositiveNumber);
  tr->add_option("--dropout", t->dropout, "rate of the spec's dropout layers (default 0.5, the paper's)")
      ->check(CLI::Range(0.0, 0.95));
  tr->add_flag("--keep-last", t->keep_last, "keep the last epoch instead of the best-validation one");
  tr->add_option("--seed", t->seed, "weight init, batch order and dropout seed");
  tr->add_option("--val-fraction", t->val_fraction, "share of samples held out for validation");
  tr->add_option("--loss-weights", t->loss_weights,
                 "weighted L2: one weight per output, comma-separated (perception: or one per waypoint); "
                 "the validation loss is weighted too")
      ->delimiter(',');
  tr->add_option("--arch", t->arch,
                 "perception architecture: spec (the firmware's, default) | wide-trunk | attitude (the last two float "
                 "only, experiments: docs/training.md; attitude reads cfn dataset --attitude-input's sets)");
  tr->callback([t] { run_train(*t); });
}

const cfn::cli::Registrar registrar{&register_train_commands};

}  // namespace
