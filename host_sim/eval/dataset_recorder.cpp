#include "host_sim/eval/dataset_recorder.hpp"

#include <cstdio>
#include <fstream>

#include "host_sim/learn/perception_architectures.hpp"
#include "shared/nn/network_spec.hpp"

namespace cfn::eval {

namespace {
constexpr std::size_t kFrameBytes = static_cast<std::size_t>(spec::kFrameWidth * spec::kFrameHeight * spec::kFrameChannels);

// Evenly spread indices: i * n / count, so the calibration set covers the whole recording.
std::vector<std::size_t> spread(std::size_t n, std::size_t count) {
  std::vector<std::size_t> idx;
  const std::size_t k = std::min(n, count);
  for (std::size_t i = 0; i < k; ++i) idx.push_back(i * n / k);
  return idx;
}
}  // namespace

DatasetRecorder::DatasetRecorder(RecorderOptions options)
    : opt_(options),
      perception_(spec::perception::kLayers.front().in_size() + (options.attitude_input ? learn::kAttitudeInputs : 0),
                  spec::kWaypointValues, learn::InputEncoding::Unit8),
      cfn_(spec::cfn_net::kInputs, spec::kStickValues) {
  if (!(opt_.filter_on_track_s >= 0.0)) throw RecorderError("recorder option filter_on_track_s must be >= 0");
  if (!(opt_.frames_after_reset_s >= 0.0)) throw RecorderError("recorder option frames_after_reset_s must be >= 0");
  if (opt_.frame_stride < 1) throw RecorderError("recorder option frame_stride must be >= 1");
  if (opt_.perturbed_views < 0) throw RecorderError("recorder option perturbed_views must be >= 0");
}

std::vector<float> DatasetRecorder::waypoint_values(const CameraSample& s) {
  std::vector<float> v;
  v.reserve(spec::kWaypointValues);
  for (const auto& w : s.waypoints_body)
    for (int i = 0; i < 3; ++i) v.push_back(static_cast<float>(w[i]));
  return v;
}

std::vector<float> DatasetRecorder::cfn_input(const CameraSample& s) {
  std::vector<float> v = waypoint_values(s);
  v.push_back(static_cast<float>(s.roll_rad));
  v.push_back(static_cast<float>(s.pitch_rad));
  for (int i = 0; i < 3; ++i) v.push_back(static_cast<float>(s.velocity_body_m_s[i]));
  return v;
}

void DatasetRecorder::add(const CameraSample& s) {
  if (s.frame) {
    if (s.frame->size() != kFrameBytes) {
      throw RecorderError("camera sample at t=" + std::to_string(s.time_us) + " us: field 'frame' has " +
                          std::to_string(s.frame->size()) + " bytes, expected " + std::to_string(kFrameBytes));
    }
    // Signed: a frame taken in the step that reset the vehicle (before the reset) counts as age < 0.
    const bool after_reset = opt_.frames_after_reset_s <= 0.0 ||
                             (s.last_reset_us && static_cast<double>(s.frame_time_us) - static_cast<double>(*s.last_reset_us) <
                                                     opt_.frames_after_reset_s * 1e6);
    const bool wanted = (s.on_track || !opt_.frames_on_track_only) && after_reset;
    if (wanted && frame_count_++ % static_cast<uint64_t>(opt_.frame_stride) == 0) {
      // The input as stored: the frame, then the attitude's bytes when asked (the same for the
      // perturbed views: their yaw offset does not move the up direction in the body frame).
      const std::array<uint8_t, learn::kAttitudeInputs> att = learn::attitude_bytes(s.attitude);
      auto input = [&](const std::vector<uint8_t>& frame) -> const uint8_t* {
        if (!opt_.attitude_input) return frame.data();
        input_.assign(frame.begin(), frame.end());
        input_.insert(input_.end(), att.begin(), att.end());
        return input_.data();
      };
      if ((opt_.perturbed_views > 0 || opt_.rerender_frames) && views_ == nullptr)
        throw RecorderError(std::string(opt_.rerender_frames ? "frames to render again" : "perturbed views") +
                            " asked for, but begin_run() gave no track views");
      if (opt_.rerender_frames) {
        // The flight camera's call at the flight's pose and time: the same camera gives the same bytes.
        const cv::Mat gray = views_->camera().render_gray(s.position_m, s.attitude, static_cast<double>(s.frame_time_us) * 1e-6);
        rerendered_.assign(gray.datastart, gray.dataend);
      }
      perception_.append_bytes(input(opt_.rerender_frames ? rerendered_ : *s.frame), waypoint_values(s).data());
      for (int k = 0; k < opt_.perturbed_views; ++k) {
        const ViewOffset off = draw_offset(opt_.view_ranges, opt_.view_seed, views_made_++);
        const PerturbedView v =
            render_perturbed_view(views_->camera(), views_->centerline(), s.progress_s, s.position_m,
                                  s.attitude, static_cast<double>(s.frame_time_us) * 1e-6, off);
        std::vector<float> t;
        for (const auto& w : v.waypoints_body)
          for (int i = 0; i < 3; ++i) t.push_back(static_cast<float>(w[i]));
        perception_.append_bytes(input(v.frame), t.data());
      }
    }
  }
  std::vector<float> sticks(s.sticks.begin(), s.sticks.end());
  if (opt_.filter_on_track_s <= 0.0) {
    cfn_.append(cfn_input(s), sticks);
    return;
  }
  if (!s.on_track) {
    close_stretch();
    return;
  }
  if (stretch_inputs_.empty()) stretch_start_us_ = s.time_us;
  stretch_last_us_ = s.time_us;
  stretch_inputs_.push_back(cfn_input(s));
  stretch_targets_.push_back(std::move(sticks));
}

void DatasetRecorder::close_stretch() {
  if (stretch_inputs_.empty()) return;
  const double length_s = static_cast<double>(stretch_last_us_ - stretch_start_us_) * 1e-6;
  if (length_s >= opt_.filter_on_track_s) {
    for (std::size_t i = 0; i < stretch_inputs_.size(); ++i) cfn_.append(stretch_inputs_[i], stretch_targets_[i]);
  } else {
    dropped_ += stretch_inputs_.size();
  }
  stretch_inputs_.clear();
  stretch_targets_.clear();
}

void DatasetRecorder::end_run() { close_stretch(); }

void write_calibration_frames(const learn::Dataset& perception, std::size_t count, const std::filesystem::path& file) {
  if (perception.empty()) throw RecorderError(file.string() + ": no camera frames to write (was the camera on?)");
  if (perception.input_encoding() != learn::InputEncoding::Unit8 ||
      perception.input_size() != static_cast<int>(kFrameBytes))
    throw RecorderError(file.string() + ": the dataset does not hold uint8 64x48 camera frames");
  std::ofstream out(file, std::ios::binary);
  if (!out) throw RecorderError(file.string() + ": cannot open for writing");
  for (std::size_t i : spread(perception.size(), count))
    out.write(reinterpret_cast<const char*>(perception.input_bytes(i)), static_cast<std::streamsize>(kFrameBytes));
  if (!out.flush()) throw RecorderError(file.string() + ": write failed");
}

void write_calibration_inputs(const learn::Dataset& cfn, std::size_t count, const std::filesystem::path& file) {
  if (cfn.empty()) throw RecorderError(file.string() + ": no CFN samples to write");
  std::ofstream out(file);
  if (!out) throw RecorderError(file.string() + ": cannot open for writing");
  out << "# CFN calibration inputs: 15 waypoint values (m), roll, pitch (rad), body velocity x y z (m/s)\n";
  char num[32];
  for (std::size_t i : spread(cfn.size(), count)) {
    const float* row = cfn.input_row(i);
    for (int j = 0; j < cfn.input_size(); ++j) {
      std::snprintf(num, sizeof num, "%s%.9g", j ? " " : "", static_cast<double>(row[j]));
      out << num;
    }
    out << '\n';
  }
  if (!out.flush()) throw RecorderError(file.string() + ": write failed");
}

}  // namespace cfn::eval
