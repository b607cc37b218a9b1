// Training data from simulated races: the camera-rate samples of RaceOptions::on_camera_frame
// turned into the two learn::Dataset files of the pipeline (docs/training.md).
//
//  perception: input = the 64x48 gray frame, stored as its uint8 bytes standing for
//              pixel / 255 (learn::InputEncoding::Unit8; the int8 network sees pixel - 128 with
//              scale 1/255, zero point -128), target = the 15 ground-truth waypoint values
//              (5 x (x, y, z), body FLU, m). With perturbed_views > 0 each kept frame is
//              followed by that many perturbed views of the same moment (perturbed_view.hpp),
//              each labelled with its own waypoints; they need begin_run(views) first.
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

#include "host_sim/eval/perturbed_view.hpp"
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
  int perturbed_views = 0;         // perturbed views added beside each kept frame (>= 0)
  ViewRanges view_ranges{};
  uint64_t view_seed = 1;          // the offsets' seed (the k-th view overall uses index k)
  // Perception frames only while the vehicle is on track (the referee's corridor flag): for
  // flights on perceived waypoints, whose drift after a miss reaches views (and labels tens of
  // metres long) that no race flies through and that would dominate an L2 loss.
  bool frames_on_track_only = false;
  // Perception frames only if taken less than this long after a reset at a missed gate
  // (CameraSample::last_reset_us): the restarts from rest, which a pilot that misses gates flies
  // often. 0: off.
  double frames_after_reset_s = 0.0;
  // Each perception sample's input is followed by the vehicle's attitude as bytes
  // (learn::attitude_bytes, 3 more inputs): the data of the `attitude` architecture
  // (learn::perception_architecture). Such a set is not the firmware network's.
  bool attitude_input = false;
  // Each kept frame is rendered again by the track views' camera at the same pose and time (a
  // zero offset) and stored in place of the flight's own frame. With TrackViews of another
  // camera (its up-tilt) than the flight's, a set holds what that camera would have seen of
  // the same flight: the states a network flown at one tilt reaches, seen at another. Needs
  // begin_run(views).
  bool rerender_frames = false;
};

class DatasetRecorder {
 public:
  explicit DatasetRecorder(RecorderOptions options = {});

  // The track's views for the perturbed views of the coming run (needed when
  // perturbed_views > 0; must outlive the run). Then feed every camera tick of the run
  // (RaceOptions::on_camera_frame), then end_run().
  void begin_run(const TrackViews* views) { views_ = views; }
  void add(const CameraSample& sample);
  // A run boundary: closes the current on-track stretch (kept if long enough).
  void end_run();

  const learn::Dataset& perception() const { return perception_; }
  const learn::Dataset& cfn() const { return cfn_; }
  std::size_t dropped_cfn_samples() const { return dropped_; }

  // The 20 CFN input values of a sample, in network order.
  static std::vector<float> cfn_input(const CameraSample& sample);
  static std::vector<float> waypoint_values(const CameraSample& sample);

 private:
  void close_stretch();

  RecorderOptions opt_;
  learn::Dataset perception_, cfn_;
  const TrackViews* views_ = nullptr;
  uint64_t views_made_ = 0;
  std::vector<std::vector<float>> stretch_inputs_, stretch_targets_;
  uint64_t stretch_start_us_ = 0, stretch_last_us_ = 0;
  std::size_t dropped_ = 0;
  uint64_t frame_count_ = 0;
  std::vector<uint8_t> input_;  // a sample's input bytes with the attitude appended
  std::vector<uint8_t> rerendered_;  // the kept frame as the views' camera sees it (rerender_frames)
};

// Up to `count` frames evenly spread over a perception dataset (Unit8, 3072 bytes a sample),
// written back to back (raw 64x48 uint8): the perception calibration file `cfn export --calib`
// reads. Throws RecorderError naming the file when there is no frame or writing fails.
void write_calibration_frames(const learn::Dataset& perception, std::size_t count, const std::filesystem::path& file);
// Up to `count` CFN inputs evenly spread over the dataset, one line of 20 numbers each: the
// CFN calibration file `cfn export --net cfn --calib` reads.
void write_calibration_inputs(const learn::Dataset& cfn, std::size_t count, const std::filesystem::path& file);

}  // namespace cfn::eval
