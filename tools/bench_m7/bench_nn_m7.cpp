// bench_nn_m7: instructions per perception frame and per MAC of the int8 kernels on the
// Cortex-M7, counted under QEMU (mps2-an500) with -icount.
//
// Counter: the SysTick (SYST_CVR, 24 bit, counting down at the processor clock as QEMU models
// it). Under -icount the virtual clock advances by a fixed time per executed instruction, so
// SysTick ticks are proportional to instructions executed. The ratio is not assumed: a
// calibration loop of a known instruction count (subs + bne, N times) is timed first and
// gives instructions per tick. QEMU counts instructions, not cycles: a real M7 has dual issue,
// load latencies, flash wait states and cache misses, so cycles differ (see docs/nn-int8.md).
#include <cstdint>
#include <cstdio>

#include "firmware/core/nn/network.hpp"
#include "firmware/weights/cfn_weights.h"
#include "firmware/weights/perception_weights.h"
#include "shared/nn/budget.hpp"

namespace {

volatile std::uint32_t& reg(std::uint32_t address) { return *reinterpret_cast<volatile std::uint32_t*>(address); }
constexpr std::uint32_t kSystCsr = 0xE000E010U, kSystRvr = 0xE000E014U, kSystCvr = 0xE000E018U;
constexpr std::uint32_t kReload = 0x00FFFFFFU;

void systick_start() {
  reg(kSystCsr) = 0;
  reg(kSystRvr) = kReload;
  reg(kSystCvr) = 0;                // any write clears the counter
  reg(kSystCsr) = (1U << 2) | 1U;   // processor clock, enabled, no interrupt
}

// Ticks elapsed from `start` (SYST_CVR counts down); valid while below 2^24 ticks.
std::uint32_t ticks_since(std::uint32_t start) { return (start - reg(kSystCvr)) & kReload; }

// 2 * n + a few instructions: `subs` and `bne` per iteration.
__attribute__((noinline)) void known_loop(std::uint32_t n) {
  __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
}

std::uint8_t g_frame[cfn::nn::kFrameBytes];
std::int8_t g_in[16384];
std::int8_t g_out[16384];

}  // namespace

int main() {
  systick_start();
  // Calibration: the difference of two loop lengths removes the call overhead.
  constexpr std::uint32_t kShort = 100000, kLong = 1100000;
  std::uint32_t t = reg(kSystCvr);
  known_loop(kShort);
  const std::uint32_t short_ticks = ticks_since(t);
  t = reg(kSystCvr);
  known_loop(kLong);
  const std::uint32_t long_ticks = ticks_since(t);
  const std::uint64_t calib_insns = 2ULL * (kLong - kShort);
  const std::uint64_t calib_ticks = long_ticks - short_ticks;
  if (calib_ticks == 0) {
    std::printf("bench_nn_m7: SysTick did not advance (run QEMU with -icount shift=0)\n");
    return 1;
  }
  // instructions = ticks * calib_insns / calib_ticks
  auto insns = [&](std::uint32_t ticks) { return (std::uint64_t{ticks} * calib_insns + calib_ticks / 2) / calib_ticks; };

  for (std::uint32_t i = 0; i < cfn::nn::kFrameBytes; ++i) g_frame[i] = static_cast<std::uint8_t>((i * 37U + (i >> 6) * 11U) & 0xFFU);
  static cfn::nn::Perception perception(cfn::weights::perception::kModel);
  std::int32_t waypoints[cfn::spec::kWaypointValues];
  perception.infer(g_frame, waypoints);  // warm-up (same work; QEMU has no caches to warm)
  t = reg(kSystCvr);
  const cfn::nn::Status s = perception.infer(g_frame, waypoints);
  const std::uint32_t frame_ticks = ticks_since(t);

  static cfn::nn::CfnNet cfn_net(cfn::weights::cfn_net::kModel);
  std::int32_t in[cfn::spec::cfn_net::kInputs] = {};
  for (std::int32_t i = 0; i < cfn::spec::cfn_net::kInputs; ++i) in[i] = (i - 7) * 30000;
  std::int32_t taer[cfn::spec::kStickValues];
  t = reg(kSystCvr);
  const cfn::nn::Status s2 = cfn_net.infer(in, taer);
  const std::uint32_t cfn_ticks = ticks_since(t);

  // Per layer (same kernels, pseudo-random int8 input of the layer's size).
  for (std::uint32_t i = 0; i < sizeof g_in; ++i) g_in[i] = static_cast<std::int8_t>((i * 73U) & 0xFFU);
  for (std::size_t l = 0; l < cfn::spec::perception::kLayers.size(); ++l) {
    const cfn::spec::Layer& layer = cfn::spec::perception::kLayers[l];
    t = reg(kSystCvr);
    const cfn::nn::Status ls = cfn::nn::run_layer(layer, cfn::weights::perception::kModel.layers[l], g_in, g_out);
    const std::uint64_t li = insns(ticks_since(t));
    const std::uint64_t lm = static_cast<std::uint64_t>(layer.macs());
    std::printf("bench_nn_m7: perception layer %u %s %lu MACs %lu instructions %lu.%02lu instructions/MAC (status %d)\n",
                static_cast<unsigned>(l), layer.op == cfn::spec::Op::Conv2d ? "conv " : "dense", static_cast<unsigned long>(lm),
                static_cast<unsigned long>(li), static_cast<unsigned long>(li / lm),
                static_cast<unsigned long>((li * 100 / lm) % 100), static_cast<int>(ls));
  }

  const std::uint64_t perception_macs = static_cast<std::uint64_t>(cfn::spec::budget::total_macs(cfn::spec::perception::kLayers));
  const std::uint64_t cfn_macs = static_cast<std::uint64_t>(cfn::spec::budget::total_macs(cfn::spec::cfn_net::kLayers));
  const std::uint64_t frame_insns = insns(frame_ticks), cfn_insns = insns(cfn_ticks);
  std::printf("bench_nn_m7: calibration %lu instructions = %lu SysTick ticks\n",
              static_cast<unsigned long>(calib_insns), static_cast<unsigned long>(calib_ticks));
  std::printf("bench_nn_m7: perception %lu instructions/frame, %lu MACs, %lu.%02lu instructions/MAC (status %d)\n",
              static_cast<unsigned long>(frame_insns), static_cast<unsigned long>(perception_macs),
              static_cast<unsigned long>(frame_insns / perception_macs),
              static_cast<unsigned long>((frame_insns * 100 / perception_macs) % 100), static_cast<int>(s));
  std::printf("bench_nn_m7: cfn %lu instructions/step, %lu MACs, %lu.%02lu instructions/MAC (status %d)\n",
              static_cast<unsigned long>(cfn_insns), static_cast<unsigned long>(cfn_macs),
              static_cast<unsigned long>(cfn_insns / cfn_macs),
              static_cast<unsigned long>((cfn_insns * 100 / cfn_macs) % 100), static_cast<int>(s2));
  return (s == cfn::nn::Status::Ok && s2 == cfn::nn::Status::Ok) ? 0 : 1;
}
