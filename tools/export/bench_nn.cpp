// bench_nn: host inference time per frame of the firmware int8 kernels (committed weights)
// against float models of the same network on the same synthetic frames: the plain-loop
// float forward of tools/export and, when host_sim/learn is in the build, its Eigen model.
// Reports MACs per second and, at the end of the one run, the float / int8 time ratios.
// Not a test: timings depend on the machine.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "firmware/core/nn/network.hpp"
#include "firmware/weights/cfn_weights.h"
#include "firmware/weights/perception_weights.h"
#include "shared/nn/budget.hpp"
#include "tools/export/exporter.hpp"
#include "tools/export/random_model.hpp"

#ifdef CFN_BENCH_WITH_LEARN
#include "host_sim/learn/model.hpp"
#endif

namespace {

using namespace cfn;

constexpr int kFrames = 16;
const double kPerceptionMacs = static_cast<double>(spec::budget::total_macs(spec::perception::kLayers));
const double kCfnMacs = static_cast<double>(spec::budget::total_macs(spec::cfn_net::kLayers));

const std::vector<std::vector<uint8_t>>& frames() {
  static const auto f = exporter::synthetic_frames(42, kFrames);
  return f;
}

void set_rates(benchmark::State& state, double macs) {
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["MAC/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * macs, benchmark::Counter::kIsRate);
}

// The committed perception network through the firmware's int8 kernels, one frame per
// iteration, with the host kernels' build `kernels` (Auto: the most the CPU has).
void perception_int8(benchmark::State& state, nn::HostKernels kernels) {
  nn::set_host_kernels(kernels);
  auto p = std::make_unique<nn::Perception>(weights::perception::kModel);
  int32_t wp[spec::kWaypointValues];
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p->infer(frames()[k++ % kFrames].data(), wp));
    benchmark::DoNotOptimize(wp);
  }
  nn::set_host_kernels(nn::HostKernels::Auto);
  set_rates(state, kPerceptionMacs);
}

void BM_PerceptionInt8Firmware(benchmark::State& state) { perception_int8(state, nn::HostKernels::Auto); }
BENCHMARK(BM_PerceptionInt8Firmware);

// The same with the kernels' baseline x86-64 build forced (SSE2 only): what a CPU without
// AVX2 gets, and the gain of the AVX2 build on this one (the same bits either way).
void BM_PerceptionInt8FirmwareBaseline(benchmark::State& state) { perception_int8(state, nn::HostKernels::Baseline); }
BENCHMARK(BM_PerceptionInt8FirmwareBaseline);

// The same capped at AVX2 (no AVX-512 VNNI): what an AVX2 CPU without AVX-512 gets, and the
// gain of the VNNI build on a CPU that has it.
void BM_PerceptionInt8FirmwareAvx2(benchmark::State& state) { perception_int8(state, nn::HostKernels::Avx2); }
BENCHMARK(BM_PerceptionInt8FirmwareAvx2);

// One perception layer of the committed weights on a fixed pseudo-random input: where the
// frame's time goes, layer by layer. The kernels' time depends on the values only through
// whether all lie at or above the layer's input zero point (the VNNI build's condition); the
// committed layers' zero points are -128, so every input does, as in a flight.
void BM_PerceptionLayerInt8(benchmark::State& state) {
  const auto index = static_cast<std::size_t>(state.range(0));
  const spec::Layer& layer = spec::perception::kLayers[index];
  std::vector<int8_t> in(static_cast<std::size_t>(layer.in_size()));
  std::vector<int8_t> out(static_cast<std::size_t>(layer.out_size()));
  uint32_t x = 12345;
  for (auto& v : in) {
    x = x * 1664525U + 1013904223U;
    v = static_cast<int8_t>(x >> 24);
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(nn::run_layer(layer, weights::perception::kModel.layers[index], in.data(), out.data()));
    benchmark::DoNotOptimize(out.data());
  }
  set_rates(state, static_cast<double>(layer.macs()));
}
BENCHMARK(BM_PerceptionLayerInt8)->DenseRange(0, static_cast<int>(spec::perception::kLayers.size()) - 1);

void BM_PerceptionFloatPlain(benchmark::State& state) {
  const auto net = exporter::random_model(exporter::NetId::Perception, 1);
  std::vector<std::vector<float>> in;
  for (const auto& f : frames()) in.push_back(exporter::frame_to_float(f));
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(exporter::forward(net, in[k++ % kFrames]));
  set_rates(state, kPerceptionMacs);
}
BENCHMARK(BM_PerceptionFloatPlain);

#ifdef CFN_BENCH_WITH_LEARN
void BM_PerceptionFloatEigen(benchmark::State& state) {
  auto model = learn::Model::from_weights(exporter::random_model(exporter::NetId::Perception, 1));
  std::vector<learn::Model::Matrix> in;
  for (const auto& f : frames()) {
    const auto x = exporter::frame_to_float(f);
    learn::Model::Matrix row(1, static_cast<Eigen::Index>(x.size()));
    for (std::size_t i = 0; i < x.size(); ++i) row(0, static_cast<Eigen::Index>(i)) = x[i];
    in.push_back(row);
  }
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(model.forward(in[k++ % kFrames], false));
  set_rates(state, kPerceptionMacs);
}
BENCHMARK(BM_PerceptionFloatEigen);
#endif

void BM_CfnInt8Firmware(benchmark::State& state) {
  nn::CfnNet net(weights::cfn_net::kModel);
  const auto inputs = exporter::random_cfn_inputs(43, kFrames);
  std::vector<std::array<int32_t, spec::cfn_net::kInputs>> q16(kFrames);
  for (int k = 0; k < kFrames; ++k)
    for (int i = 0; i < spec::cfn_net::kInputs; ++i) q16[k][i] = static_cast<int32_t>(inputs[k][i] * 65536.0);
  int32_t taer[spec::kStickValues];
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(net.infer(q16[k++ % kFrames].data(), taer));
    benchmark::DoNotOptimize(taer);
  }
  set_rates(state, kCfnMacs);
}
BENCHMARK(BM_CfnInt8Firmware);

void BM_CfnFloatPlain(benchmark::State& state) {
  const auto net = exporter::random_model(exporter::NetId::Cfn, 1);
  const auto inputs = exporter::random_cfn_inputs(43, kFrames);
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(exporter::forward(net, inputs[k++ % kFrames]));
  set_rates(state, kCfnMacs);
}
BENCHMARK(BM_CfnFloatPlain);

// Console output as usual, and the time per iteration of each benchmark kept for the ratios.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      if (r.run_type == Run::RT_Iteration && r.iterations > 0) {
        // CPU time: the machine's cores are shared, wall time would measure the neighbours.
        seconds_[r.benchmark_name()] = r.cpu_accumulated_time / static_cast<double>(r.iterations);
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void print_ratio(const char* what, const std::string& float_name, const std::string& int8_name) const {
    const auto f = seconds_.find(float_name), i = seconds_.find(int8_name);
    if (f == seconds_.end() || i == seconds_.end()) return;
    std::printf("%s: float / int8 CPU time = %.2f (%s %.1f us, %s %.1f us per frame)\n", what, f->second / i->second,
                float_name.c_str(), f->second * 1e6, int8_name.c_str(), i->second * 1e6);
  }

 private:
  std::map<std::string, double> seconds_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_ratio("perception (plain float loops)", "BM_PerceptionFloatPlain", "BM_PerceptionInt8Firmware");
  reporter.print_ratio("perception (Eigen float model)", "BM_PerceptionFloatEigen", "BM_PerceptionInt8Firmware");
  reporter.print_ratio("cfn (plain float loops)", "BM_CfnFloatPlain", "BM_CfnInt8Firmware");
  benchmark::Shutdown();
  return 0;
}
