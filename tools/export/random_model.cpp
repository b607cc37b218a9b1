#include "tools/export/random_model.hpp"

#include <algorithm>
#include <cmath>

namespace cfn::exporter {

SeededRandom::SeededRandom(uint64_t seed) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL;  // splitmix64 step: no zero state for any seed
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  s_ = (z ^ (z >> 31)) | 1;
}

uint64_t SeededRandom::next() {
  s_ ^= s_ << 13;
  s_ ^= s_ >> 7;
  s_ ^= s_ << 17;
  return s_;
}

double SeededRandom::uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }

int SeededRandom::integer(int lo, int hi) {
  return lo + static_cast<int>(next() % static_cast<uint64_t>(hi - lo + 1));
}

learn::NetworkWeights random_layers(const std::string& name, const spec::Layer* layers, std::size_t n, uint64_t seed) {
  SeededRandom rng(seed);
  learn::NetworkWeights net;
  net.name = name;
  for (std::size_t i = 0; i < n; ++i) {
    const spec::Layer& s = layers[i];
    learn::LayerWeights l;
    l.kind = s.op == spec::Op::Conv2d ? learn::LayerKind::Conv2d : learn::LayerKind::Dense;
    l.in_h = s.in_h;
    l.in_w = s.in_w;
    l.in_c = s.in_c;
    l.out_c = s.out_c;
    l.kernel = s.kernel;
    l.stride = s.stride;
    l.pad = s.pad;
    l.relu = s.relu;
    const double bound = std::sqrt(6.0 / (double{1} * s.kernel * s.kernel * s.in_c));
    l.weights.resize(static_cast<std::size_t>(s.weight_count()));
    for (float& w : l.weights) w = static_cast<float>(rng.uniform(-bound, bound));
    l.bias.resize(static_cast<std::size_t>(s.out_c));
    for (float& b : l.bias) b = static_cast<float>(rng.uniform(-0.1, 0.1));
    net.layers.push_back(std::move(l));
  }
  return net;
}

std::vector<std::vector<uint8_t>> synthetic_frames(uint64_t seed, int count) {
  SeededRandom rng(seed);
  const int w = spec::kFrameWidth, h = spec::kFrameHeight;
  std::vector<std::vector<uint8_t>> frames;
  for (int f = 0; f < count; ++f) {
    std::vector<double> img(static_cast<std::size_t>(w * h));
    const double sky = rng.uniform(140, 230), ground = rng.uniform(30, 120);
    const int horizon = rng.integer(h / 4, 3 * h / 4);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) img[y * w + x] = y < horizon ? sky - 0.8 * y : ground + 0.5 * (y - horizon);
    const int gates = rng.integer(0, 3);
    for (int g = 0; g < gates; ++g) {
      const int gw = rng.integer(6, 40), gh = rng.integer(6, 30), t = rng.integer(1, 3);
      const int x0 = rng.integer(-gw / 2, w - gw / 2), y0 = rng.integer(-gh / 2, h - gh / 2);
      const double v = rng.uniform() < 0.5 ? rng.uniform(0, 40) : rng.uniform(200, 255);
      for (int y = y0; y < y0 + gh; ++y)
        for (int x = x0; x < x0 + gw; ++x) {
          if (y < 0 || y >= h || x < 0 || x >= w) continue;
          const bool edge = y < y0 + t || y >= y0 + gh - t || x < x0 + t || x >= x0 + gw - t;
          if (edge) img[y * w + x] = v;
        }
    }
    std::vector<uint8_t> frame(img.size());
    for (std::size_t i = 0; i < img.size(); ++i) {
      frame[i] = static_cast<uint8_t>(std::clamp(std::lround(img[i] + rng.uniform(-8, 8)), 0L, 255L));
    }
    frames.push_back(std::move(frame));
  }
  return frames;
}

std::vector<float> frame_to_float(const std::vector<uint8_t>& frame) {
  std::vector<float> x(frame.size());
  for (std::size_t i = 0; i < frame.size(); ++i) x[i] = static_cast<float>(frame[i] / 255.0);
  return x;
}

std::vector<std::vector<float>> random_cfn_inputs(uint64_t seed, int count) {
  SeededRandom rng(seed);
  std::vector<std::vector<float>> out;
  for (int n = 0; n < count; ++n) {
    std::vector<float> x;
    for (int k = 0; k < spec::kWaypointCount; ++k) {
      x.push_back(static_cast<float>(rng.uniform(1, 15)));
      x.push_back(static_cast<float>(rng.uniform(-4, 4)));
      x.push_back(static_cast<float>(rng.uniform(-4, 4)));
    }
    x.push_back(static_cast<float>(rng.uniform(-0.6, 0.6)));
    x.push_back(static_cast<float>(rng.uniform(-0.6, 0.6)));
    x.push_back(static_cast<float>(rng.uniform(0, 12)));
    x.push_back(static_cast<float>(rng.uniform(-3, 3)));
    x.push_back(static_cast<float>(rng.uniform(-3, 3)));
    out.push_back(std::move(x));
  }
  return out;
}

}  // namespace cfn::exporter
