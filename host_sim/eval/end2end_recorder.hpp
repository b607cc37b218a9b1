// The End2End baseline's training set (the paper's "ours" baseline): camera frame + vehicle
// state -> the TAER sticks of a PID pilot, by imitation. Each kept camera tick gives
//  - the flown view, labelled with the sticks the firmware's pilot answered, and
//  - `perturbed_per_frame` views from a displaced camera (sideways and vertical offset up to
//    max_offset_m, yaw up to max_yaw_rad, uniform, seeded), labelled with the corrective sticks:
//    the core's own racing pilot (pilot::fly_racing_pilot, the pilot's gains) on the Q16.16
//    inputs the firmware would get at the displaced pose (ground-truth waypoints seen from there,
//    its attitude, the velocity in its body frame).
// Rows: input [frame gray / 255, HWC (3072) | roll, pitch (rad), body velocity x, y, z (m/s)],
// target [T, A, E, R].
#pragma once

#include "host_sim/eval/race.hpp"
#include "host_sim/learn/dataset.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace cfn::render {
class Camera;
}
namespace cfn::world {
class Centerline;
}

namespace cfn::eval {

struct End2EndRecorderOptions {
  int frame_stride = 6;          // keep every n-th camera tick (>= 1)
  int perturbed_per_frame = 1;   // displaced views per kept tick (>= 0)
  double max_offset_m = 1.0;
  double max_yaw_rad = 0.25;
  uint64_t seed = 1;
};

class End2EndRecorder {
 public:
  // pilot: "pid1" | "pid2" (whose gains label the displaced views); camera and centerline of
  // the track being flown, kept by reference.
  End2EndRecorder(const std::string& pilot, const world::Centerline& centerline, const render::Camera& camera,
                  End2EndRecorderOptions options, learn::Dataset& out);
  void add(const CameraSample& sample);  // RaceOptions::on_camera_frame (camera on)

  // The state inputs of a pose: roll, pitch, body velocity.
  static std::array<float, 5> state_of(const Eigen::Quaterniond& attitude, const Eigen::Vector3d& velocity_world);

 private:
  bool pid2_;
  const world::Centerline& centerline_;
  const render::Camera& camera_;
  End2EndRecorderOptions opt_;
  learn::Dataset& out_;
  uint64_t ticks_ = 0;
  uint64_t rng_;
};

}  // namespace cfn::eval
