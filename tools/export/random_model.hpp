// Seeded stand-ins until trained networks and real camera frames exist: a randomly
// initialised network for a spec, synthetic camera frames and random CFN inputs. All
// deterministic from the seed (own generator maths, no std distributions, whose output
// differs between standard libraries).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "host_sim/learn/network_weights.hpp"
#include "shared/nn/network_spec.hpp"

namespace cfn::exporter {

// splitmix64-seeded xorshift; uniform() in [0, 1) with 53 bits.
class SeededRandom {
 public:
  explicit SeededRandom(uint64_t seed);
  uint64_t next();
  double uniform();
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int integer(int lo, int hi);  // inclusive

 private:
  uint64_t s_;
};

// He-uniform weights (+-sqrt(6 / fan_in)), bias uniform in +-0.1.
template <std::size_t N>
learn::NetworkWeights random_network(const std::string& name, const std::array<spec::Layer, N>& layers, uint64_t seed);

// 64 x 48 gray frames as the float net reads them (p / 255, HWC, one channel): a sky/ground
// gradient, a few gate-like rectangle outlines and pixel noise. Also as uint8 for the firmware.
std::vector<std::vector<uint8_t>> synthetic_frames(uint64_t seed, int count);
std::vector<float> frame_to_float(const std::vector<uint8_t>& frame);

// CFN inputs: 5 waypoints ahead (x 1..15 m, y, z +-4 m), roll/pitch +-0.6 rad, velocity
// x 0..12, y, z +-3 m/s.
std::vector<std::vector<float>> random_cfn_inputs(uint64_t seed, int count);

learn::NetworkWeights random_layers(const std::string& name, const spec::Layer* layers, std::size_t n, uint64_t seed);

template <std::size_t N>
learn::NetworkWeights random_network(const std::string& name, const std::array<spec::Layer, N>& layers, uint64_t seed) {
  return random_layers(name, layers.data(), N, seed);
}

}  // namespace cfn::exporter
