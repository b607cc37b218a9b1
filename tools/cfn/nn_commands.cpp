// `cfn nn budget`, `cfn nn golden`, `cfn nn compare` and `cfn export`: the int8 inference
// path from the command line (docs/nn-int8.md).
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
