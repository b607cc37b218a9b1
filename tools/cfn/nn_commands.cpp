// `cfn nn budget`, `cfn nn golden`, `cfn nn compare` and `cfn export`: the int8 inference
// path from the command line (docs/nn-int8.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "shared/nn/budget.hpp"
#include "tools/cfn/registry.hpp"
#include "tools/export/exporter.hpp"
#include "tools/export/float_forward.hpp"
#include "tools/export/golden.hpp"
#include "tools/export/int8_reference.hpp"

namespace {

using namespace cfn;

template <std::size_t N>
void print_network(const char* name, const std::array<spec::Layer, N>& layers) {
  std::printf("%s\n  %-5s %-6s %-13s %-13s %12s %12s %10s %11s\n", name, "layer", "op", "input HxWxC",
              "output HxWxC", "MACs", "weight B", "param B", "activation");
  for (std::size_t i = 0; i < N; ++i) {
    const spec::Layer& l = layers[i];
    char in[32], out[32];
    std::snprintf(in, sizeof in, "%dx%dx%d", l.in_h, l.in_w, l.in_c);
    std::snprintf(out, sizeof out, "%dx%dx%d", l.out_h(), l.out_w(), l.out_c);
    std::printf("  %-5zu %-6s %-13s %-13s %12lld %12lld %10lld %11d\n", i,
                l.op == spec::Op::Conv2d ? "conv" : "dense", in, out, static_cast<long long>(l.macs()),
                static_cast<long long>(spec::budget::weight_bytes(l)),
                static_cast<long long>(spec::budget::param_bytes(l)), l.out_size());
  }
  std::printf("  total: %lld MACs, %lld weight bytes, %lld param bytes, arena %lld bytes (2 x %d)\n\n",
              static_cast<long long>(spec::budget::total_macs(layers)),
              static_cast<long long>(spec::budget::total_weight_bytes(layers)),
              static_cast<long long>(spec::budget::total_param_bytes(layers)),
              static_cast<long long>(spec::budget::arena_bytes(layers)), spec::budget::max_activation(layers));
}

void print_budget() {
  namespace b = spec::budget;
  print_network("perception", spec::perception::kLayers);
  print_network("cfn", spec::cfn_net::kLayers);
  std::printf("frame (perception + cfn): %lld MACs of %lld (%.1f ms at 1.4 cycles/MAC, 480 MHz; frame 16.7 ms)\n",
              static_cast<long long>(b::kFrameMacs), static_cast<long long>(b::kMaxMacsPerFrame),
              static_cast<double>(b::kFrameMacs) * 1.4 / 480e6 * 1e3);
  std::printf("int8 weights: %lld bytes of %lld\narena: %lld bytes of %lld\n",
              static_cast<long long>(b::kFrameWeightBytes), static_cast<long long>(b::kMaxWeightBytes),
              static_cast<long long>(b::kFrameArenaBytes), static_cast<long long>(b::kMaxArenaBytes));
}

struct ExportOptions {
  std::string net = "perception";
  std::string model;
  std::string calib;
  std::string out = "firmware/weights";
  long long seed = -1;
  int count = exporter::kDefaultCalibrationCount;
  std::string blob_out;  // also write the run-time weights file
  bool blob_only = false;
};

void run_export(const ExportOptions& o) {
  using namespace exporter;
  const NetId id = parse_net_id(o.net);
  learn::NetworkWeights net;
  std::vector<std::vector<float>> calib;
  std::string provenance;
  if (o.seed >= 0) {
    if (!o.model.empty()) throw ModelError("--random-seed and --model are exclusive");
    net = random_model(id, static_cast<uint64_t>(o.seed));
    calib = o.calib.empty() ? random_calibration(id, static_cast<uint64_t>(o.seed), o.count) : load_calibration(id, o.calib);
    provenance = random_provenance(id, static_cast<uint64_t>(o.seed), static_cast<int>(calib.size()));
  } else {
    if (o.calib.empty()) throw ModelError("--model needs --calib FILE (calibration inputs of the trained network)");
    net = load_model_weights(id, o.model);
    calib = load_calibration(id, o.calib);
    provenance = trained_provenance(o.model, o.calib, calib.size());
  }
  const QuantizedNetwork q = quantize_for_firmware(id, net, calib);
  if (!o.blob_out.empty()) {
    write_model_blob_file(q, id, o.blob_out);
    std::printf("wrote %s (run-time weights file, model hash 0x%016llx)\n", o.blob_out.c_str(),
                static_cast<unsigned long long>(model_hash(q)));
    if (o.blob_only) return;
  }
  const GeneratedFiles files = generate_c_arrays(q, id, provenance);
  write_files(files, o.out);
  std::printf("wrote %s/%s and %s/%s (model hash 0x%016llx)\n", o.out.c_str(), files.header_name.c_str(),
              o.out.c_str(), files.source_name.c_str(), static_cast<unsigned long long>(model_hash(q)));
}

void run_compare(const std::string& net_name, long long seed, int count) {
  using namespace exporter;
  const NetId id = parse_net_id(net_name);
  const auto net = random_model(id, static_cast<uint64_t>(seed));
  const auto q = quantize_for_firmware(id, net, random_calibration(id, static_cast<uint64_t>(seed), kDefaultCalibrationCount));
  const auto validation = random_calibration(id, static_cast<uint64_t>(seed) + 1000, count);
  double sq = 0, lo = 1e300, hi = -1e300, worst = 0;
  std::size_t n = 0;
  for (const auto& x : validation) {
    const auto f = forward(net, x);
    const auto y = dequantize_output(q, reference_network(q, quantize_input(q, x)));
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double e = y[i] - f[i];
      sq += e * e;
      worst = std::max(worst, std::fabs(e));
      lo = std::min(lo, double{f[i]});
      hi = std::max(hi, double{f[i]});
      ++n;
    }
  }
  const double rms = std::sqrt(sq / static_cast<double>(n));
  std::printf("%s, random seed %lld, %d validation inputs: float output range [%.4f, %.4f], int8-float RMS %.5f "
              "(%.2f %% of range), max %.5f\n", net_name.c_str(), seed, count, lo, hi, rms, 100 * rms / (hi - lo), worst);
}

// A real value through int8 and back (the quantizer's rounding and clamping).
double round_trip(double v, const exporter::TensorQuantization& t) {
  const double q = std::clamp(std::round(v / t.scale) + t.zero_point, -128.0, 127.0);
  return t.scale * (q - t.zero_point);
}

// Where the int8 network's error comes from: the float network with one quantization step
// applied at a time (the others left in float), on the same inputs.
void print_error_sources(const learn::NetworkWeights& net, const exporter::QuantizedNetwork& q,
                         const std::vector<std::vector<float>>& validation) {
  using namespace exporter;
  // The float network with the int8 weights (dequantized; layer 0's folded input scales undone).
  // wq_layer[i]: only layer i's weights quantized.
  learn::NetworkWeights wq = net;
  std::vector<learn::NetworkWeights> wq_layer(net.layers.size(), net);
  for (std::size_t i = 0; i < wq.layers.size(); ++i) {
    auto& l = wq.layers[i];
    const std::size_t per = l.weights.size() / static_cast<std::size_t>(l.out_c);
    for (std::size_t c = 0; c < static_cast<std::size_t>(l.out_c); ++c)
      for (std::size_t j = 0; j < per; ++j) {
        const double fold = i == 0 && !q.inputs.empty() ? q.inputs[j].quant.scale : 1.0;
        l.weights[c * per + j] =
            static_cast<float>(q.layers[i].weights[c * per + j] * q.layers[i].weight_scale[c] / fold);
      }
    wq_layer[i].layers[i] = l;
  }
  // The float network one layer at a time, rounding the hidden layers' outputs (hidden) or the
  // network output (not hidden) to their int8 grid.
  auto run_rounded = [&](const std::vector<float>& x, bool hidden) {
    std::vector<float> a = x;
    for (std::size_t i = 0; i < net.layers.size(); ++i) {
      learn::NetworkWeights one;
      one.name = net.name;
      one.layers = {net.layers[i]};
      a = forward(one, a);
      if ((i + 1 < net.layers.size()) == hidden)
        for (float& v : a) v = static_cast<float>(round_trip(v, q.layers[i].output));
    }
    return a;
  };
  struct Source {
    const char* name;
    double sq = 0, mx = 0;
  } sources[] = {{"int8 weights (and their folded input scales) alone"},
                 {"int8 hidden activations alone"},
                 {"int8 output alone"}};
  std::vector<Source> layer_sources(net.layers.size(), Source{"int8 weights of layer"});
  std::size_t count = 0;
  for (const auto& x : validation) {
    const auto f = forward(net, x);
    const std::vector<float> y[] = {forward(wq, x), run_rounded(x, true), run_rounded(x, false)};
    std::vector<std::vector<float>> yl;
    for (const auto& w : wq_layer) yl.push_back(forward(w, x));
    for (std::size_t i = 0; i < f.size(); ++i, ++count) {
      auto add = [&](Source& s, double e) {
        s.sq += e * e;
        s.mx = std::max(s.mx, std::fabs(e));
      };
      for (std::size_t k = 0; k < 3; ++k) add(sources[k], y[k][i] - f[i]);
      for (std::size_t k = 0; k < yl.size(); ++k) add(layer_sources[k], yl[k][i] - f[i]);
    }
  }
  const double n = static_cast<double>(count);
  for (const auto& s : sources) std::printf("  float net with %s: RMS %.5f, max %.5f\n", s.name, std::sqrt(s.sq / n), s.mx);
  for (std::size_t k = 0; k < layer_sources.size(); ++k)
    std::printf("    of which layer %zu's weights alone: RMS %.5f, max %.5f\n", k, std::sqrt(layer_sources[k].sq / n),
                layer_sources[k].mx);
}

// Per-input quantization error of the CFN inputs: the single tensor scale (format 1) against
// one scale per input (format 2), on `validation` (default: the calibration inputs). With a
// model, also the float output error caused by the input quantization alone, and the whole
// int8 network against float.
void run_input_error(const std::string& calib_path, const std::string& validation_path, const std::string& model_path) {
  using namespace exporter;
  const auto calib = load_calibration(NetId::Cfn, calib_path);
  const auto validation = validation_path.empty() ? calib : load_calibration(NetId::Cfn, validation_path);
  const std::size_t n_in = static_cast<std::size_t>(spec::cfn_net::kInputs);
  double lo = 0, hi = 0;
  std::vector<double> in_lo(n_in, 0.0), in_hi(n_in, 0.0);
  for (const auto& x : calib)
    for (std::size_t j = 0; j < n_in; ++j) {
      lo = std::min(lo, double{x[j]}), hi = std::max(hi, double{x[j]});
      in_lo[j] = std::min(in_lo[j], double{x[j]}), in_hi[j] = std::max(in_hi[j], double{x[j]});
    }
  const TensorQuantization one = activation_quantization(lo, hi);
  std::vector<TensorQuantization> per(n_in);
  for (std::size_t j = 0; j < n_in; ++j) per[j] = activation_quantization(in_lo[j], in_hi[j]);
  const char* names[] = {"wp1.x", "wp1.y", "wp1.z", "wp2.x", "wp2.y", "wp2.z", "wp3.x", "wp3.y", "wp3.z", "wp4.x",
                         "wp4.y", "wp4.z", "wp5.x", "wp5.y", "wp5.z", "roll",  "pitch", "vx",    "vy",    "vz"};
  std::printf("CFN input quantization, calibration %s (%zu inputs), validation %zu inputs\n", calib_path.c_str(),
              calib.size(), validation.size());
  std::printf("| input | one scale: step | RMS | max | per input: step | RMS | max |\n|---|---|---|---|---|---|---|\n");
  for (std::size_t j = 0; j < n_in; ++j) {
    double sq1 = 0, mx1 = 0, sq2 = 0, mx2 = 0;
    for (const auto& x : validation) {
      const double e1 = round_trip(x[j], one) - x[j], e2 = round_trip(x[j], per[j]) - x[j];
      sq1 += e1 * e1, sq2 += e2 * e2;
      mx1 = std::max(mx1, std::fabs(e1)), mx2 = std::max(mx2, std::fabs(e2));
    }
    const double n = static_cast<double>(validation.size());
    const bool angle = j == 15 || j == 16;  // rad, shown in degrees
    const double k = angle ? 180.0 / M_PI : 1.0;
    std::printf("| %s (%s) | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f |\n", names[j], angle ? "deg" : (j < 15 ? "m" : "m/s"),
                k * one.scale, k * std::sqrt(sq1 / n), k * mx1, k * per[j].scale, k * std::sqrt(sq2 / n), k * mx2);
  }
  if (model_path.empty()) return;
  const auto net = load_model_weights(NetId::Cfn, model_path);
  const auto q = quantize_for_firmware(NetId::Cfn, net, calib);
  double sq_one = 0, sq_per = 0, sq_int8 = 0, mx_one = 0, mx_per = 0, mx_int8 = 0;
  std::size_t count = 0, far_off = 0;
  // An input whose int8 sticks are this far from float on some stick (normalised units) is
  // counted apart: a few such inputs (a sharp switch of the float network) make most of the RMS.
  constexpr double kFarOff = 0.1;
  for (const auto& x : validation) {
    std::vector<float> x1 = x, x2 = x;
    for (std::size_t j = 0; j < n_in; ++j) {
      x1[j] = static_cast<float>(round_trip(x[j], one));
      x2[j] = static_cast<float>(round_trip(x[j], per[j]));
    }
    const auto f = forward(net, x), f1 = forward(net, x1), f2 = forward(net, x2);
    const auto y = dequantize_output(q, reference_network(q, quantize_input(q, x)));
    double worst_stick = 0;
    for (std::size_t i = 0; i < f.size(); ++i) worst_stick = std::max(worst_stick, std::fabs(y[i] - f[i]));
    if (worst_stick > kFarOff) ++far_off;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double e1 = f1[i] - f[i], e2 = f2[i] - f[i], e3 = y[i] - f[i];
      sq_one += e1 * e1, sq_per += e2 * e2, sq_int8 += e3 * e3;
      mx_one = std::max(mx_one, std::fabs(e1)), mx_per = std::max(mx_per, std::fabs(e2)),
      mx_int8 = std::max(mx_int8, std::fabs(e3));
      ++count;
    }
  }
  const double n = static_cast<double>(count);
  std::printf("\nmodel %s, TAER sticks (normalised units), error against the float network:\n"
              "  float net on one-scale-quantized inputs: RMS %.5f, max %.5f\n"
              "  float net on per-input-quantized inputs: RMS %.5f, max %.5f\n"
              "  int8 network (per-input, integer reference = firmware): RMS %.5f, max %.5f\n",
              model_path.c_str(), std::sqrt(sq_one / n), mx_one, std::sqrt(sq_per / n), mx_per, std::sqrt(sq_int8 / n),
              mx_int8);
  std::printf("  inputs where an int8 stick is more than %.2f from float: %zu of %zu\n", kFarOff, far_off,
              validation.size());
  print_error_sources(net, q, validation);
}

void register_nn_commands(CLI::App& app) {
  auto* nn = app.add_subcommand("nn", "int8 inference: embedded budget, golden vectors, float-vs-int8");
  nn->require_subcommand(1);
  nn->add_subcommand("budget", "MACs, weight bytes and arena bytes per layer and in total")->callback(print_budget);

  auto golden_dir = std::make_shared<std::string>("tests/firmware/core/nn/golden");
  auto* golden = nn->add_subcommand("golden", "write the firmware kernel tests' golden vectors (run after cfn export)");
  golden->add_option("--out-dir", *golden_dir, "folder of nn_golden.h and perception_golden.h");
  golden->callback([golden_dir] {
    const std::pair<const char*, std::string> files[] = {
        {"nn_golden.h", exporter::generate_golden_header()},
        {"perception_golden.h", exporter::generate_perception_golden_header()}};
    for (const auto& [name, text] : files) {
      const std::string path = *golden_dir + "/" + name;
      std::FILE* f = std::fopen(path.c_str(), "wb");
      if (!f) throw exporter::ExportError(path + ": cannot open for writing");
      const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
      if (std::fclose(f) != 0 || !ok) throw exporter::ExportError(path + ": write failed");
      std::printf("wrote %s\n", path.c_str());
    }
  });

  auto cmp = std::make_shared<ExportOptions>();
  cmp->seed = 1;
  cmp->count = 200;
  auto* compare = nn->add_subcommand("compare", "int8 (reference) against float on a validation set (random-init model)");
  compare->add_option("--net", cmp->net, "perception | cfn")->required();
  compare->add_option("--random-seed", cmp->seed, "seed of the random-init model");
  compare->add_option("--count", cmp->count, "validation inputs");
  compare->callback([cmp] { run_compare(cmp->net, cmp->seed, cmp->count); });

  auto ie = std::make_shared<ExportOptions>();
  auto validation = std::make_shared<std::string>();
  auto* input_error = nn->add_subcommand("input-error", "CFN input quantization error: one scale vs one per input");
  input_error->add_option("--calib", ie->calib, "CFN calibration inputs (20 numbers a line)")->required();
  input_error->add_option("--validation", *validation, "inputs to measure on (default: the calibration inputs)");
  input_error->add_option("--model", ie->model, "trained CFN model file: also the effect on the sticks");
  input_error->callback([ie, validation] { run_input_error(ie->calib, *validation, ie->model); });

  auto opt = std::make_shared<ExportOptions>();
  auto* ex = app.add_subcommand("export", "quantize a network to int8 and write firmware/weights/<net>_weights.{h,cpp}");
  ex->add_option("--net", opt->net, "perception | cfn")->required();
  ex->add_option("--model", opt->model, "trained model file (host_sim/learn format)");
  ex->add_option("--calib", opt->calib, "calibration inputs (perception: raw 64x48 frames; cfn: 20 numbers a line)");
  ex->add_option("--out", opt->out, "output folder");
  ex->add_option("--random-seed", opt->seed, "export a randomly initialised network (calibrated on random inputs)");
  ex->add_option("--calib-count", opt->count, "random calibration inputs with --random-seed");
  ex->add_option("--blob-out", opt->blob_out, "also write the run-time weights file (cfn race --perception-model)");
  ex->add_flag("--blob-only", opt->blob_only, "with --blob-out: write only the run-time weights file");
  ex->callback([opt] {
    if (opt->seed < 0 && opt->model.empty()) throw exporter::ModelError("cfn export: give --model FILE or --random-seed N");
    run_export(*opt);
  });
}

const cfn::cli::Registrar registrar{&register_nn_commands};

}  // namespace
