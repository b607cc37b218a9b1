#include "tools/export/float_forward.hpp"

#include <algorithm>

namespace cfn::exporter {

spec::Layer to_spec(const learn::LayerWeights& l) {
  spec::Layer s{};
  s.op = l.kind == learn::LayerKind::Conv2d ? spec::Op::Conv2d : spec::Op::Dense;
  s.in_h = l.in_h;
  s.in_w = l.in_w;
  s.in_c = l.in_c;
  s.out_c = l.out_c;
  s.kernel = l.kernel;
  s.stride = l.stride;
  s.pad = l.pad;
  s.relu = l.relu;
  s.dropout_after = false;
  return s;
}

void validate(const learn::NetworkWeights& net) {
  const std::string where = "network '" + net.name + "'";
  if (net.layers.empty()) throw ModelError(where + ": field 'layers' is empty");
  for (std::size_t i = 0; i < net.layers.size(); ++i) {
    const auto& l = net.layers[i];
    const spec::Layer s = to_spec(l);
    const std::string at = where + " layer " + std::to_string(i) + ": ";
    if (s.in_h <= 0 || s.in_w <= 0 || s.in_c <= 0 || s.out_c <= 0 || s.kernel <= 0 || s.stride <= 0 || s.pad < 0) {
      throw ModelError(at + "fields 'in_h', 'in_w', 'in_c', 'out_c', 'kernel', 'stride' must be positive, 'pad' >= 0");
    }
    if (s.op == spec::Op::Dense && (s.in_h != 1 || s.in_w != 1 || s.kernel != 1 || s.pad != 0)) {
      throw ModelError(at + "a dense layer needs in_h = in_w = kernel = 1 and pad = 0");
    }
    if (s.op == spec::Op::Conv2d && (s.out_h() <= 0 || s.out_w() <= 0)) {
      throw ModelError(at + "field 'kernel' is larger than the padded input");
    }
    if (l.weights.size() != static_cast<std::size_t>(s.weight_count())) {
      throw ModelError(at + "field 'weights' has " + std::to_string(l.weights.size()) + " values, expected " +
                       std::to_string(s.weight_count()));
    }
    if (l.bias.size() != static_cast<std::size_t>(s.out_c)) {
      throw ModelError(at + "field 'bias' has " + std::to_string(l.bias.size()) + " values, expected " +
                       std::to_string(s.out_c));
    }
    if (i > 0 && s.in_size() != to_spec(net.layers[i - 1]).out_size()) {
      throw ModelError(at + "input size " + std::to_string(s.in_size()) + " is not the previous layer's output size " +
                       std::to_string(to_spec(net.layers[i - 1]).out_size()));
    }
  }
}

namespace {

std::vector<float> run_float_layer(const learn::LayerWeights& l, const std::vector<float>& in) {
  const spec::Layer s = to_spec(l);
  std::vector<float> out(static_cast<std::size_t>(s.out_size()));
  if (s.op == spec::Op::Dense) {
    for (int o = 0; o < s.out_c; ++o) {
      double acc = l.bias[o];
      for (int i = 0; i < s.in_c; ++i) acc += double{l.weights[static_cast<std::size_t>(o) * s.in_c + i]} * in[i];
      out[o] = static_cast<float>(acc);
    }
  } else {
    const int oh = s.out_h(), ow = s.out_w(), k = s.kernel;
    for (int oy = 0; oy < oh; ++oy)
      for (int ox = 0; ox < ow; ++ox)
        for (int oc = 0; oc < s.out_c; ++oc) {
          double acc = l.bias[oc];
          for (int ky = 0; ky < k; ++ky)
            for (int kx = 0; kx < k; ++kx) {
              const int iy = oy * s.stride - s.pad + ky, ix = ox * s.stride - s.pad + kx;
              if (iy < 0 || iy >= s.in_h || ix < 0 || ix >= s.in_w) continue;  // zero padding
              for (int ic = 0; ic < s.in_c; ++ic) {
                acc += double{l.weights[((static_cast<std::size_t>(oc) * k + ky) * k + kx) * s.in_c + ic]} *
                       in[(static_cast<std::size_t>(iy) * s.in_w + ix) * s.in_c + ic];
              }
            }
          out[(static_cast<std::size_t>(oy) * ow + ox) * s.out_c + oc] = static_cast<float>(acc);
        }
  }
  if (l.relu) for (float& v : out) v = std::max(v, 0.0f);
  return out;
}

}  // namespace

std::vector<std::vector<float>> forward_all(const learn::NetworkWeights& net, const std::vector<float>& input) {
  if (net.layers.empty()) throw ModelError("network '" + net.name + "': field 'layers' is empty");
  const std::size_t want = static_cast<std::size_t>(to_spec(net.layers[0]).in_size());
  if (input.size() != want) {
    throw ModelError("network '" + net.name + "': input has " + std::to_string(input.size()) +
                     " values, layer 0 reads " + std::to_string(want));
  }
  std::vector<std::vector<float>> outs;
  outs.reserve(net.layers.size());
  const std::vector<float>* cur = &input;
  for (const auto& l : net.layers) {
    outs.push_back(run_float_layer(l, *cur));
    cur = &outs.back();
  }
  return outs;
}

std::vector<float> forward(const learn::NetworkWeights& net, const std::vector<float>& input) {
  return forward_all(net, input).back();
}

}  // namespace cfn::exporter
