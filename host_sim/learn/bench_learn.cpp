// bench_learn: perception net throughput on one core.
//   BM_PerceptionTrainStep/32 : forward(training) + L2 loss + backward + Adam, batch 32
//   BM_PerceptionForward/1    : inference, batch 1
//   BM_WideTrunkTrainStep/32, BM_WideTrunkForward/1: the same for the trainer's wide-trunk
//                               architecture (perception_architectures.hpp), to compare in one run
// items_per_second is samples per second.
#include <benchmark/benchmark.h>

#include "host_sim/learn/adam.hpp"
#include "host_sim/learn/loss.hpp"
#include "host_sim/learn/model.hpp"
#include "host_sim/learn/perception_architectures.hpp"

namespace {

using cfn::learn::Rng;

Eigen::MatrixXf random_matrix(Eigen::Index rows, Eigen::Index cols, uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXf m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.uniform());
  return m;
}

cfn::learn::Model perception_model(const char* arch) {
  const cfn::learn::PerceptionArchitecture a = cfn::learn::perception_architecture(arch);
  return cfn::learn::Model(a.network_name, a.layers, 1);
}

void train_steps(benchmark::State& state, const char* arch) {
  const auto batch = static_cast<Eigen::Index>(state.range(0));
  cfn::learn::Model model = perception_model(arch);
  cfn::learn::Adam adam(1e-4f);
  const Eigen::MatrixXf x = random_matrix(batch, model.input_size(), 2);
  const Eigen::MatrixXf t = random_matrix(batch, model.output_size(), 3);
  for (auto _ : state) {
    model.zero_grad();
    Eigen::MatrixXf grad;
    const Eigen::MatrixXf y = model.forward(x, true);
    benchmark::DoNotOptimize(cfn::learn::l2_loss<float>(y, t, &grad));
    model.backward(grad, false);
    adam.step(model);
  }
  state.SetItemsProcessed(state.iterations() * batch);
}

void forwards(benchmark::State& state, const char* arch) {
  const auto batch = static_cast<Eigen::Index>(state.range(0));
  cfn::learn::Model model = perception_model(arch);
  const Eigen::MatrixXf x = random_matrix(batch, model.input_size(), 2);
  for (auto _ : state) benchmark::DoNotOptimize(model.forward(x, false));
  state.SetItemsProcessed(state.iterations() * batch);
}

void BM_PerceptionTrainStep(benchmark::State& state) { train_steps(state, "spec"); }
void BM_WideTrunkTrainStep(benchmark::State& state) { train_steps(state, "wide-trunk"); }
void BM_PerceptionForward(benchmark::State& state) { forwards(state, "spec"); }
void BM_WideTrunkForward(benchmark::State& state) { forwards(state, "wide-trunk"); }
BENCHMARK(BM_PerceptionTrainStep)->Arg(32)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WideTrunkTrainStep)->Arg(32)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PerceptionForward)->Arg(1)->Arg(32)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WideTrunkForward)->Arg(1)->Arg(32)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
