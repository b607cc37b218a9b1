// Frames per second of the onboard camera on the demo scene: the network's 64 x 48 gray view
// (what the race renders at 60 Hz) and the 320 x 240 colour view. Not a test.
#include "host_sim/render/background.hpp"
#include "host_sim/render/ground_warp.hpp"
#include "host_sim/render/camera.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <opencv2/core/utility.hpp>

namespace {

using cfn::render::Camera;
using cfn::render::CameraParams;
using cfn::render::Condition;

// Flies the camera along the demo corridor so every frame differs (sim time 1/60 s apart).
void fly(benchmark::State& state, const Camera& cam, bool gray) {
  const auto pose = cfn::render::demo_pose();
  int k = 0;
  for (auto _ : state) {
    const double t = k / 60.0;
    const Eigen::Vector3d p = pose.position_m + Eigen::Vector3d(0.2 * (k % 100), 0.03 * (k % 100), 0);
    cv::Mat m = gray ? cam.render_gray(p, pose.attitude, t) : cam.render_color(p, pose.attitude, t);
    benchmark::DoNotOptimize(m.data);
    ++k;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Gray64x48(benchmark::State& state) {
  CameraParams p;
  if (state.range(1) > 0) p.supersample = static_cast<int>(state.range(1));
  const Camera cam(cfn::render::demo_scene(), p, static_cast<Condition>(state.range(0)), 1);
  fly(state, cam, true);
}
// Args: condition (kAllConditions order), supersample (0 = the default).
BENCHMARK(BM_Gray64x48)->ArgsProduct({benchmark::CreateDenseRange(0, 7, 1), {0, 2, 4}})->Unit(benchmark::kMicrosecond);

// A race-sized course: 20 gates on a 70 m circle, markers every 4 m on both sides (220).
void fly_race_course(benchmark::State& state, int supersample = cfn::render::kShippedSupersample) {
  cfn::render::Scene scene;
  constexpr double kRadius = 35.0, kPi = 3.14159265358979323846;
  for (int i = 0; i < 20; ++i) {
    const double a = 2 * kPi * i / 20;
    cfn::render::GateGeometry g;
    g.center = {kRadius * std::cos(a), kRadius * std::sin(a), 2.5};
    g.normal = {-std::sin(a), std::cos(a), 0};
    g.right = g.normal.cross(Eigen::Vector3d::UnitZ());
    scene.gates.push_back(g);
  }
  for (int i = 0; i < 55; ++i) {
    const double a = 2 * kPi * i / 55;
    scene.left_markers.push_back({(kRadius - 3) * std::cos(a), (kRadius - 3) * std::sin(a), 0});
    scene.right_markers.push_back({(kRadius + 3) * std::cos(a), (kRadius + 3) * std::sin(a), 0});
  }
  CameraParams params;
  params.supersample = supersample;
  const Camera cam(scene, params, static_cast<Condition>(state.range(0)), 1);
  int k = 0;
  for (auto _ : state) {
    const double a = 0.01 * k;
    const Eigen::Vector3d p(kRadius * std::cos(a), kRadius * std::sin(a), 2.0);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(a + kPi / 2, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
    cv::Mat m = cam.render_gray(p, q, k / 60.0);
    benchmark::DoNotOptimize(m.data);
    ++k;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
void BM_Gray64x48_RaceCourse(benchmark::State& state) { fly_race_course(state); }
BENCHMARK(BM_Gray64x48_RaceCourse)->DenseRange(0, 7)->Unit(benchmark::kMicrosecond);

// The same course at two times supersampling instead of three (`--camera-supersample 2`): not
// the shipped network's camera, so it answers no goal (docs/performance.md).
void BM_Gray64x48_RaceCourseSupersample2(benchmark::State& state) { fly_race_course(state, 2); }
BENCHMARK(BM_Gray64x48_RaceCourseSupersample2)->DenseRange(0, 7)->Unit(benchmark::kMicrosecond);

// The same frames as a CPU without AVX2 draws them: the background pass's scalar loop
// (host_sim/render/background.hpp) and the ground by cv::warpPerspective and the scalar blend
// (ground_warp.hpp); beside the one above, the AVX2 builds' gain in one run.
void BM_Gray64x48_RaceCourseNoAvx2(benchmark::State& state) {
  cfn::render::detail::force_scalar_background(true);
  cfn::render::detail::force_scalar_ground_warp(true);
  fly_race_course(state);
  cfn::render::detail::force_scalar_ground_warp(false);
  cfn::render::detail::force_scalar_background(false);
}
BENCHMARK(BM_Gray64x48_RaceCourseNoAvx2)->DenseRange(0, 7)->Unit(benchmark::kMicrosecond);

void BM_Color320x240(benchmark::State& state) {
  CameraParams p;
  p.width = 320;
  p.height = 240;
  p.supersample = 2;
  const Camera cam(cfn::render::demo_scene(), p, static_cast<Condition>(state.range(0)), 1);
  fly(state, cam, false);
}
BENCHMARK(BM_Color320x240)->DenseRange(0, 7)->Unit(benchmark::kMicrosecond);

}  // namespace

// One core, as in the race: OpenCV's own worker threads are switched off.
int main(int argc, char** argv) {
  cv::setNumThreads(0);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
