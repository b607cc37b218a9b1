#include "host_sim/learn/model_file.hpp"

#include <cstring>

#include "host_sim/learn/binary_io.hpp"

namespace cfn::learn {

namespace {

constexpr uint32_t kMaxNameLength = 255;
constexpr uint32_t kMaxLayers = 64;
constexpr int32_t kMaxDimension = 1 << 20;

const char* field_name(int i) {
  static const char* const names[] = {"in_h", "in_w", "in_c", "out_c", "kernel", "stride", "pad"};
  return names[i];
}

int32_t field(const spec::Layer& l, int i) {
  const int32_t v[] = {l.in_h, l.in_w, l.in_c, l.out_c, l.kernel, l.stride, l.pad};
  return v[i];
}

}  // namespace

const char* to_string(ModelFileProblem problem) {
  switch (problem) {
    case ModelFileProblem::CannotOpen: return "cannot open";
    case ModelFileProblem::WriteFailed: return "write failed";
    case ModelFileProblem::BadMagic: return "bad magic";
    case ModelFileProblem::WrongVersion: return "wrong format version";
    case ModelFileProblem::Truncated: return "truncated";
    case ModelFileProblem::TrailingBytes: return "trailing bytes";
    case ModelFileProblem::BadHeader: return "bad header";
    case ModelFileProblem::ChecksumMismatch: return "checksum mismatch";
    case ModelFileProblem::NameMismatch: return "name mismatch";
    case ModelFileProblem::ShapeMismatch: return "shape mismatch";
  }
  return "unknown problem";
}

ModelFileError::ModelFileError(std::filesystem::path file, ModelFileProblem problem, const std::string& detail)
    : std::runtime_error(file.string() + ": " + to_string(problem) + ": " + detail),
      file_(std::move(file)),
      problem_(problem) {}

void write_model_file(const NetworkWeights& nw, const std::vector<spec::Layer>& layers,
                      const std::filesystem::path& file) {
  if (nw.layers.size() != layers.size() || layers.empty() || layers.size() > kMaxLayers)
    throw ModelFileError(file, ModelFileProblem::WriteFailed, "layer list and weights disagree in length");
  if (nw.name.empty() || nw.name.size() > kMaxNameLength)
    throw ModelFileError(file, ModelFileProblem::WriteFailed, "network name must be 1..255 bytes");
  detail::ByteWriter w;
  w.bytes(kModelMagic, sizeof kModelMagic);
  w.u32(kModelFormatVersion);
  w.u32(static_cast<uint32_t>(nw.name.size()));
  w.bytes(nw.name.data(), nw.name.size());
  w.u32(static_cast<uint32_t>(layers.size()));
  for (const spec::Layer& l : layers) {
    w.u8(l.op == spec::Op::Conv2d ? 0 : 1);
    w.u8(l.relu ? 1 : 0);
    w.u8(l.dropout_after ? 1 : 0);
    w.u8(0);
    for (int i = 0; i < 7; ++i) w.i32(field(l, i));
  }
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const LayerWeights& lw = nw.layers[i];
    if (lw.weights.size() != static_cast<std::size_t>(layers[i].weight_count()) ||
        lw.bias.size() != static_cast<std::size_t>(layers[i].out_c))
      throw ModelFileError(file, ModelFileProblem::WriteFailed,
                           "layer " + std::to_string(i) + " weight or bias count differs from its shape");
    for (float v : lw.weights) w.f32(v);
    for (float v : lw.bias) w.f32(v);
  }
  w.checksum();
  const std::string err = detail::write_file_atomically(file, w.data());
  if (!err.empty()) throw ModelFileError(file, ModelFileProblem::WriteFailed, err);
}

NetworkWeights read_model_file(const std::filesystem::path& file, const std::vector<spec::Layer>& expected,
                               const std::string& expected_name) {
  std::string io_error;
  const std::vector<uint8_t> data = detail::read_whole_file(file, &io_error);
  if (!io_error.empty()) throw ModelFileError(file, ModelFileProblem::CannotOpen, io_error);
  detail::ByteReader r(data.data(), data.size());
  NetworkWeights nw;
  std::vector<spec::Layer> layers;
  try {
    char magic[8];
    r.bytes(magic, sizeof magic, "magic");
    if (std::memcmp(magic, kModelMagic, sizeof magic) != 0)
      throw ModelFileError(file, ModelFileProblem::BadMagic, "the file does not start with \"CFNMODEL\"");
    const uint32_t version = r.u32("format version");
    if (version != kModelFormatVersion)
      throw ModelFileError(file, ModelFileProblem::WrongVersion,
                           "format version " + std::to_string(version) + ", this reader understands " +
                               std::to_string(kModelFormatVersion));
    const uint32_t name_length = r.u32("name length");
    if (name_length == 0 || name_length > kMaxNameLength)
      throw ModelFileError(file, ModelFileProblem::BadHeader,
                           "name length " + std::to_string(name_length) + " not in 1..255");
    nw.name.resize(name_length);
    r.bytes(nw.name.data(), name_length, "name");
    const uint32_t count = r.u32("layer count");
    if (count == 0 || count > kMaxLayers)
      throw ModelFileError(file, ModelFileProblem::BadHeader,
                           "layer count " + std::to_string(count) + " not in 1..64");
    uint64_t value_count = 0;
    for (uint32_t i = 0; i < count; ++i) {
      spec::Layer l{};
      const uint8_t op = r.u8("layer op");
      const uint8_t relu = r.u8("layer relu");
      const uint8_t dropout = r.u8("layer dropout");
      r.u8("layer reserved");
      const std::string at = "layer " + std::to_string(i) + " ";
      if (op > 1) throw ModelFileError(file, ModelFileProblem::BadHeader, at + "op " + std::to_string(op) + " is neither 0 (conv) nor 1 (dense)");
      if (relu > 1 || dropout > 1) throw ModelFileError(file, ModelFileProblem::BadHeader, at + "relu/dropout flag is not 0 or 1");
      l.op = op == 0 ? spec::Op::Conv2d : spec::Op::Dense;
      l.relu = relu == 1;
      l.dropout_after = dropout == 1;
      int32_t* fields[] = {&l.in_h, &l.in_w, &l.in_c, &l.out_c, &l.kernel, &l.stride, &l.pad};
      for (int f = 0; f < 7; ++f) {
        *fields[f] = r.i32(field_name(f));
        const int32_t lo = f == 6 ? 0 : 1;
        if (*fields[f] < lo || *fields[f] > kMaxDimension)
          throw ModelFileError(file, ModelFileProblem::BadHeader,
                               at + field_name(f) + " = " + std::to_string(*fields[f]) + " out of range");
      }
      value_count += static_cast<uint64_t>(l.out_c) * static_cast<uint64_t>(l.kernel) *
                         static_cast<uint64_t>(l.kernel) * static_cast<uint64_t>(l.in_c) +
                     static_cast<uint64_t>(l.out_c);
      layers.push_back(l);
    }
    const uint64_t expected_size = r.offset() + value_count * 4 + 8;
    if (data.size() < expected_size)
      throw ModelFileError(file, ModelFileProblem::Truncated,
                           std::to_string(data.size()) + " bytes, the header describes " +
                               std::to_string(expected_size));
    if (data.size() > expected_size)
      throw ModelFileError(file, ModelFileProblem::TrailingBytes,
                           std::to_string(data.size() - expected_size) + " bytes after the checksum");
    const uint64_t computed = detail::fnv1a64(data.data(), data.size() - 8);
    detail::ByteReader tail(data.data() + data.size() - 8, 8);
    const uint64_t stored = tail.u64("checksum");
    if (computed != stored)
      throw ModelFileError(file, ModelFileProblem::ChecksumMismatch, "FNV-1a-64 of the contents does not match the stored checksum");
    for (const spec::Layer& l : layers) {
      LayerWeights lw = layer_weights_shape(l);
      lw.weights.resize(static_cast<std::size_t>(l.out_c) * l.kernel * l.kernel * l.in_c);
      for (float& v : lw.weights) v = r.f32("weights");
      lw.bias.resize(static_cast<std::size_t>(l.out_c));
      for (float& v : lw.bias) v = r.f32("bias");
      nw.layers.push_back(std::move(lw));
    }
  } catch (const detail::Truncated& t) {
    throw ModelFileError(file, ModelFileProblem::Truncated, "file ends inside the " + t.field);
  }
  if (!expected_name.empty() && nw.name != expected_name)
    throw ModelFileError(file, ModelFileProblem::NameMismatch,
                         "network '" + nw.name + "' in the file, expected '" + expected_name + "'");
  if (layers.size() != expected.size())
    throw ModelFileError(file, ModelFileProblem::ShapeMismatch,
                         std::to_string(layers.size()) + " layers in the file, the spec has " +
                             std::to_string(expected.size()));
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const spec::Layer& a = layers[i];
    const spec::Layer& b = expected[i];
    const std::string at = "layer " + std::to_string(i) + " ";
    if (a.op != b.op) throw ModelFileError(file, ModelFileProblem::ShapeMismatch, at + "op differs (conv vs dense)");
    for (int f = 0; f < 7; ++f)
      if (field(a, f) != field(b, f))
        throw ModelFileError(file, ModelFileProblem::ShapeMismatch,
                             at + field_name(f) + " is " + std::to_string(field(a, f)) + " in the file, the spec expects " +
                                 std::to_string(field(b, f)));
    if (a.relu != b.relu) throw ModelFileError(file, ModelFileProblem::ShapeMismatch, at + "relu flag differs");
    if (a.dropout_after != b.dropout_after)
      throw ModelFileError(file, ModelFileProblem::ShapeMismatch, at + "dropout flag differs");
  }
  return nw;
}

void save_model(const Model& model, const std::filesystem::path& file) {
  write_model_file(model.weights(), model.layers(), file);
}

void save_model(const End2EndModel& model, const std::filesystem::path& file) {
  std::vector<spec::Layer> layers = model.trunk().layers();
  layers.insert(layers.end(), model.head().layers().begin(), model.head().layers().end());
  write_model_file(model.weights(), layers, file);
}

Model load_model(const std::filesystem::path& file, const std::vector<spec::Layer>& expected,
                 const std::string& expected_name) {
  return Model::from_weights(read_model_file(file, expected, expected_name), expected);
}

End2EndModel load_end2end(const std::filesystem::path& file, const std::vector<spec::Layer>& trunk,
                          const std::vector<spec::Layer>& head, const std::string& expected_name) {
  std::vector<spec::Layer> all = trunk;
  all.insert(all.end(), head.begin(), head.end());
  return End2EndModel::from_weights(read_model_file(file, all, expected_name), trunk, head);
}

}  // namespace cfn::learn
