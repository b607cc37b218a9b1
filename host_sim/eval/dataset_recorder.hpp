// Training data from simulated races: the camera-rate samples of RaceOptions::on_camera_frame
// turned into the two learn::Dataset files of the pipeline (docs/training.md).
//
//  perception: input = the 64x48 gray frame as HWC floats pixel / 255 (the int8 network sees
//              pixel - 128 with scale 1/255, zero point -128), target = the 15 ground-truth
//              waypoint values (5 x (x, y, z), body FLU, m).
//  cfn:        input = the 15 waypoint values then roll, pitch (rad), body velocity x, y, z
//              (m/s) (shared/nn/network_spec.hpp kStateValues), target = the TAER sticks the
//              (PID) pilot answered with.
//
// On-track filtering (the paper's temporary buffers): with filter_on_track_s > 0 CFN samples
// are buffered while the referee says "on track"; a stretch is kept only if it lasted at least
// that long, otherwise it is dropped when the flag goes off or the run ends. Perception samples
// are never filtered: their labels are ground truth wherever the vehicle is.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "host_sim/eval/race.hpp"
#include "host_sim/learn/dataset.hpp"

namespace cfn::eval {

// Bad recorder options or an unusable sample (what() names the field).
class RecorderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RecorderOptions {
  double filter_on_track_s = 0.0;  // 0: keep every CFN sample
  int frame_stride = 1;            // keep every n-th camera frame for perception (>= 1)
};

class DatasetRecorder {
 public:
  explicit DatasetRecorder(RecorderOptions options = {});

  // Feed every camera tick of a run (RaceOptions::on_camera_frame), then end_run().
  void add(const CameraSample& sample);
  // A run boundary: closes the current on-track stretch (kept if long enough).
  void end_run();

  const learn::Dataset& perception() const { return perception_; }
  const learn::Dataset& cfn() const { return cfn_; }
  // The raw uint8 frames kept for perception, in order (3072 bytes each).
  const std::vector<std::vector<uint8_t>>& frames() const { return frames_; }
  std::size_t dropped_cfn_samples() const { return dropped_; }

  // The 20 CFN input values of a sample, in network order.
  static std::vector<float> cfn_input(const CameraSample& sample);
  static std::vector<float> waypoint_values(const CameraSample& sample);

 private:
  void close_stretch();

  RecorderOptions opt_;
  learn::Dataset perception_, cfn_;
  std::vector<std::vector<uint8_t>> frames_;
  std::vector<std::vector<float>> stretch_inputs_, stretch_targets_;
  uint64_t stretch_start_us_ = 0, stretch_last_us_ = 0;
  std::size_t dropped_ = 0;
  uint64_t frame_count_ = 0;
};

// Up to `count` frames evenly spread over `frames`, written back to back (raw 64x48 uint8):
// the perception calibration file `cfn export --calib` reads. Throws RecorderError naming the
// file when frames is empty or writing fails.
void write_calibration_frames(const std::vector<std::vector<uint8_t>>& frames, std::size_t count,
                              const std::filesystem::path& file);
// Up to `count` CFN inputs evenly spread over the dataset, one line of 20 numbers each: the
// CFN calibration file `cfn export --net cfn --calib` reads.
void write_calibration_inputs(const learn::Dataset& cfn, std::size_t count, const std::filesystem::path& file);

}  // namespace cfn::eval
