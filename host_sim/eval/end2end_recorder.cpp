#include "host_sim/eval/end2end_recorder.hpp"

#include "firmware/core/pilot/racing_pilot.hpp"
#include "host_sim/bridge/sim_messages.hpp"
#include "host_sim/render/camera.hpp"
#include "host_sim/world/centerline.hpp"
#include "host_sim/world/waypoints.hpp"

#include <opencv2/core.hpp>

#include <cmath>
#include <stdexcept>

namespace cfn::eval {
namespace {

double uniform(uint64_t& state, double lo, double hi) {  // SplitMix64
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return lo + (hi - lo) * static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

math::Vec3 vec_q16(const Eigen::Vector3d& v) {
  return {fx::Q16::from_raw(bridge::to_q16(v.x())), fx::Q16::from_raw(bridge::to_q16(v.y())),
          fx::Q16::from_raw(bridge::to_q16(v.z()))};
}

void append(learn::Dataset& out, const std::vector<uint8_t>& frame, const std::array<float, 5>& state,
            const std::array<double, 4>& sticks) {
  std::vector<float> in;
  in.reserve(frame.size() + state.size());
  for (uint8_t p : frame) in.push_back(learn::unit8_value(p));
  in.insert(in.end(), state.begin(), state.end());
  out.append(in, {static_cast<float>(sticks[0]), static_cast<float>(sticks[1]), static_cast<float>(sticks[2]),
                  static_cast<float>(sticks[3])});
}

}  // namespace

End2EndRecorder::End2EndRecorder(const std::string& pilot, const world::Centerline& centerline,
                                 const render::Camera& camera, End2EndRecorderOptions options, learn::Dataset& out)
    : pid2_(pilot == "pid2"), centerline_(centerline), camera_(camera), opt_(options), out_(out), rng_(options.seed) {
  if (pilot != "pid1" && pilot != "pid2") throw std::invalid_argument("End2End labels come from pid1 or pid2, not " + pilot);
  if (opt_.frame_stride < 1 || opt_.perturbed_per_frame < 0) throw std::invalid_argument("End2End recorder: bad stride");
}

std::array<float, 5> End2EndRecorder::state_of(const Eigen::Quaterniond& att, const Eigen::Vector3d& v_world) {
  const auto rp = roll_pitch_rad(att);
  const Eigen::Vector3d v = att.conjugate() * v_world;
  return {static_cast<float>(rp[0]), static_cast<float>(rp[1]), static_cast<float>(v.x()), static_cast<float>(v.y()),
          static_cast<float>(v.z())};
}

void End2EndRecorder::add(const CameraSample& s) {
  if (s.frame == nullptr) throw std::invalid_argument("End2End recorder: the race must run the camera");
  if (ticks_++ % static_cast<uint64_t>(opt_.frame_stride) != 0) return;
  append(out_, *s.frame, state_of(s.attitude, s.velocity_world_m_s), s.sticks);
  const pilot::RacingPilotGains gains = pid2_ ? pilot::default_pid2_gains() : pilot::default_pid1_gains();
  for (int k = 0; k < opt_.perturbed_per_frame; ++k) {
    const Eigen::Vector3d offset_body(0.0, uniform(rng_, -opt_.max_offset_m, opt_.max_offset_m),
                                      uniform(rng_, -opt_.max_offset_m, opt_.max_offset_m));
    const double yaw = uniform(rng_, -opt_.max_yaw_rad, opt_.max_yaw_rad);
    const Eigen::Vector3d pos = s.position_m + s.attitude * offset_body;
    const Eigen::Quaterniond att =
        (Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())) * s.attitude).normalized();
    const auto wps = world::ground_truth_waypoints(centerline_, s.progress_s, pos, att);
    pilot::PilotInput in{};
    for (std::size_t i = 0; i < pilot::kWaypointCount; ++i) in.waypoints_body_m[i] = vec_q16(wps[i]);
    in.attitude = {fx::Q16::from_raw(bridge::to_q16(att.w())), fx::Q16::from_raw(bridge::to_q16(att.x())),
                   fx::Q16::from_raw(bridge::to_q16(att.y())), fx::Q16::from_raw(bridge::to_q16(att.z()))};
    in.velocity_body_m_s = vec_q16(att.conjugate() * s.velocity_world_m_s);
    const ctl::Sticks st = pilot::fly_racing_pilot(gains, in);
    auto d = [](fx::Q16 q) { return static_cast<double>(q.raw()) / 65536.0; };
    const cv::Mat gray = camera_.render_gray(pos, att, static_cast<double>(s.time_us) * 1e-6);
    const std::vector<uint8_t> frame(gray.datastart, gray.dataend);
    append(out_, frame, state_of(att, s.velocity_world_m_s), {d(st.throttle), d(st.aileron), d(st.elevator), d(st.rudder)});
  }
}

}  // namespace cfn::eval
