#include "host_sim/learn/dataset.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>

#include <unistd.h>

#include "host_sim/learn/binary_io.hpp"
#include "host_sim/learn/model.hpp"

namespace cfn::learn {

namespace {
constexpr char kDatasetMagic[8] = {'C', 'F', 'N', 'D', 'A', 'T', 'A', 'S'};
constexpr uint32_t kDatasetFormatVersion = 2;  // 1 (float inputs, no encoding field) is still read

const char* to_string(DatasetFileProblem p) {
  switch (p) {
    case DatasetFileProblem::CannotOpen: return "cannot open";
    case DatasetFileProblem::WriteFailed: return "write failed";
    case DatasetFileProblem::BadMagic: return "bad magic";
    case DatasetFileProblem::WrongVersion: return "wrong format version";
    case DatasetFileProblem::Truncated: return "truncated";
    case DatasetFileProblem::TrailingBytes: return "trailing bytes";
    case DatasetFileProblem::BadHeader: return "bad header";
    case DatasetFileProblem::ChecksumMismatch: return "checksum mismatch";
  }
  return "unknown problem";
}
}  // namespace

DatasetFileError::DatasetFileError(std::filesystem::path file, DatasetFileProblem problem, const std::string& detail)
    : std::runtime_error(file.string() + ": " + to_string(problem) + ": " + detail),
      file_(std::move(file)),
      problem_(problem) {}

Dataset::Dataset(int input_size, int target_size, InputEncoding encoding)
    : input_size_(input_size), target_size_(target_size), encoding_(encoding) {
  if (input_size <= 0 || target_size <= 0)
    throw std::invalid_argument("Dataset: input_size and target_size must be positive");
  if (encoding != InputEncoding::Float32 && encoding != InputEncoding::Unit8)
    throw std::invalid_argument("Dataset: unknown input encoding");
}

void Dataset::append_bytes(const uint8_t* input, const float* target) {
  if (encoding_ != InputEncoding::Unit8)
    throw std::invalid_argument("Dataset::append_bytes: the dataset stores float inputs");
  bytes_.insert(bytes_.end(), input, input + input_size_);
  targets_.insert(targets_.end(), target, target + target_size_);
  ++count_;
}

Dataset Dataset::subset(const std::vector<std::size_t>& rows) const {
  Dataset out(input_size_, target_size_, encoding_);
  out.reserve(rows.size());
  const std::size_t in = static_cast<std::size_t>(input_size_), tg = static_cast<std::size_t>(target_size_);
  for (std::size_t r : rows) {
    if (r >= count_) throw std::out_of_range("Dataset: row " + std::to_string(r) + " of " + std::to_string(count_));
    if (encoding_ == InputEncoding::Unit8)
      out.bytes_.insert(out.bytes_.end(), bytes_.begin() + static_cast<std::ptrdiff_t>(r * in),
                        bytes_.begin() + static_cast<std::ptrdiff_t>((r + 1) * in));
    else
      out.inputs_.insert(out.inputs_.end(), inputs_.begin() + static_cast<std::ptrdiff_t>(r * in),
                         inputs_.begin() + static_cast<std::ptrdiff_t>((r + 1) * in));
    out.targets_.insert(out.targets_.end(), targets_.begin() + static_cast<std::ptrdiff_t>(r * tg),
                        targets_.begin() + static_cast<std::ptrdiff_t>((r + 1) * tg));
    ++out.count_;
  }
  return out;
}

void Dataset::append(const Eigen::Ref<const Eigen::VectorXf>& input, const Eigen::Ref<const Eigen::VectorXf>& target) {
  if (input.size() != input_size_ || target.size() != target_size_)
    throw std::invalid_argument("Dataset::append: sample has " + std::to_string(input.size()) + " inputs / " +
                                std::to_string(target.size()) + " targets, the dataset holds " +
                                std::to_string(input_size_) + " / " + std::to_string(target_size_));
  if (encoding_ != InputEncoding::Float32)
    throw std::invalid_argument("Dataset::append: float inputs into a uint8 (Unit8) dataset; use append_bytes");
  inputs_.insert(inputs_.end(), input.data(), input.data() + input.size());
  targets_.insert(targets_.end(), target.data(), target.data() + target.size());
  ++count_;
}

void Dataset::append(const std::vector<float>& input, const std::vector<float>& target) {
  append(Eigen::Map<const Eigen::VectorXf>(input.data(), static_cast<Eigen::Index>(input.size())),
         Eigen::Map<const Eigen::VectorXf>(target.data(), static_cast<Eigen::Index>(target.size())));
}

void Dataset::append_rows(const Eigen::MatrixXf& inputs, const Eigen::MatrixXf& targets) {
  if (inputs.rows() != targets.rows())
    throw std::invalid_argument("Dataset::append_rows: " + std::to_string(inputs.rows()) + " input rows but " +
                                std::to_string(targets.rows()) + " target rows");
  for (Eigen::Index i = 0; i < inputs.rows(); ++i) {
    const Eigen::VectorXf in = inputs.row(i).transpose();
    const Eigen::VectorXf tg = targets.row(i).transpose();
    append(in, tg);
  }
}

void Dataset::append(const Dataset& other) {
  if (other.empty()) return;
  if (other.input_size_ != input_size_ || other.target_size_ != target_size_ || other.encoding_ != encoding_)
    throw std::invalid_argument("Dataset::append: datasets differ in input or target size or input encoding");
  inputs_.insert(inputs_.end(), other.inputs_.begin(), other.inputs_.end());
  bytes_.insert(bytes_.end(), other.bytes_.begin(), other.bytes_.end());
  targets_.insert(targets_.end(), other.targets_.begin(), other.targets_.end());
  count_ += other.count_;
}

void Dataset::reserve(std::size_t samples) {
  if (encoding_ == InputEncoding::Unit8) {
    bytes_.reserve(samples * static_cast<std::size_t>(input_size_));
    targets_.reserve(samples * static_cast<std::size_t>(target_size_));
    return;
  }
  inputs_.reserve(samples * static_cast<std::size_t>(input_size_));
  targets_.reserve(samples * static_cast<std::size_t>(target_size_));
}

namespace {
Eigen::MatrixXf gather(const std::vector<float>& data, int width, std::size_t count,
                       const std::vector<std::size_t>& rows) {
  Eigen::MatrixXf out(static_cast<Eigen::Index>(rows.size()), width);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    if (rows[r] >= count)
      throw std::out_of_range("Dataset: row " + std::to_string(rows[r]) + " of " + std::to_string(count));
    out.row(static_cast<Eigen::Index>(r)) =
        Eigen::Map<const Eigen::RowVectorXf>(data.data() + rows[r] * static_cast<std::size_t>(width), width);
  }
  return out;
}
Eigen::MatrixXf gather_unit8(const std::vector<uint8_t>& data, int width, std::size_t count,
                             const std::vector<std::size_t>& rows) {
  Eigen::MatrixXf out(static_cast<Eigen::Index>(rows.size()), width);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    if (rows[r] >= count)
      throw std::out_of_range("Dataset: row " + std::to_string(rows[r]) + " of " + std::to_string(count));
    const uint8_t* row = data.data() + rows[r] * static_cast<std::size_t>(width);
    for (int j = 0; j < width; ++j) out(static_cast<Eigen::Index>(r), j) = unit8_value(row[j]);
  }
  return out;
}
std::vector<std::size_t> all_rows(std::size_t n) {
  std::vector<std::size_t> rows(n);
  for (std::size_t i = 0; i < n; ++i) rows[i] = i;
  return rows;
}
}  // namespace

Eigen::MatrixXf Dataset::gather_inputs(const std::vector<std::size_t>& rows) const {
  if (encoding_ == InputEncoding::Unit8) return gather_unit8(bytes_, input_size_, count_, rows);
  return gather(inputs_, input_size_, count_, rows);
}
Eigen::MatrixXf Dataset::gather_targets(const std::vector<std::size_t>& rows) const {
  return gather(targets_, target_size_, count_, rows);
}
Eigen::MatrixXf Dataset::inputs() const { return gather_inputs(all_rows(count_)); }
Eigen::MatrixXf Dataset::targets() const { return gather_targets(all_rows(count_)); }

std::vector<std::size_t> shuffled_order(std::size_t n, uint64_t seed) {
  std::vector<std::size_t> order = all_rows(n);
  Rng rng(seed);
  for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  return order;
}

std::vector<std::vector<std::size_t>> minibatches(std::size_t n, int batch, uint64_t seed) {
  if (batch <= 0) throw std::invalid_argument("minibatches: batch size must be positive");
  const std::vector<std::size_t> order = shuffled_order(n, seed);
  std::vector<std::vector<std::size_t>> out;
  for (std::size_t i = 0; i < n; i += static_cast<std::size_t>(batch))
    out.emplace_back(order.begin() + static_cast<std::ptrdiff_t>(i),
                     order.begin() + static_cast<std::ptrdiff_t>(std::min(n, i + static_cast<std::size_t>(batch))));
  return out;
}

namespace {

// FNV-1a-64, continued over further bytes (binary_io's fnv1a64 is the one-shot form).
constexpr uint64_t kFnvOffset = 14695981039346656037ULL;
uint64_t fnv_update(uint64_t h, const uint8_t* p, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

// Buffered little-endian writer to a temporary file, hashing what it writes; commit() appends
// the checksum and renames the file into place.
class StreamWriter {
 public:
  explicit StreamWriter(const std::filesystem::path& file) : file_(file), tmp_(file) {
    tmp_ += ".tmp." + std::to_string(::getpid());
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    if (!out_) throw DatasetFileError(file_, DatasetFileProblem::WriteFailed, "cannot create " + tmp_.string());
  }
  ~StreamWriter() {
    if (!committed_) {
      out_.close();
      std::error_code ignored;
      std::filesystem::remove(tmp_, ignored);
    }
  }
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const uint8_t*>(p);
    hash_ = fnv_update(hash_, b, n);
    buf_.insert(buf_.end(), b, b + n);
    if (buf_.size() >= (1u << 20)) flush();
  }
  void u32(uint32_t v) {
    uint8_t b[4];
    for (int i = 0; i < 4; ++i) b[i] = static_cast<uint8_t>(v >> (8 * i));
    bytes(b, 4);
  }
  void u64(uint64_t v) {
    uint8_t b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<uint8_t>(v >> (8 * i));
    bytes(b, 8);
  }
  void f32(float v) {
    uint32_t u;
    std::memcpy(&u, &v, 4);
    u32(u);
  }
  void commit() {
    u64(hash_);
    flush();
    out_.close();
    if (!out_) throw DatasetFileError(file_, DatasetFileProblem::WriteFailed, "write to " + tmp_.string() + " failed");
    std::error_code ec;
    std::filesystem::rename(tmp_, file_, ec);
    if (ec) throw DatasetFileError(file_, DatasetFileProblem::WriteFailed, "rename of " + tmp_.string() + " failed: " + ec.message());
    committed_ = true;
  }

 private:
  void flush() {
    out_.write(reinterpret_cast<const char*>(buf_.data()), static_cast<std::streamsize>(buf_.size()));
    buf_.clear();
  }
  std::filesystem::path file_, tmp_;
  std::ofstream out_;
  std::vector<uint8_t> buf_;
  uint64_t hash_ = kFnvOffset;
  bool committed_ = false;
};

// Reads a file front to back in chunks, hashing every byte handed out.
class StreamReader {
 public:
  StreamReader(const std::filesystem::path& file, uint64_t size) : file_(file), size_(size) {
    in_.open(file, std::ios::binary);
    if (!in_) throw DatasetFileError(file, DatasetFileProblem::CannotOpen, "cannot open for reading");
  }
  void bytes(void* out, std::size_t n, const char* field) {
    if (pos_ + n > size_) throw DatasetFileError(file_, DatasetFileProblem::Truncated, std::string("file ends inside the ") + field);
    in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    if (static_cast<std::size_t>(in_.gcount()) != n)
      throw DatasetFileError(file_, DatasetFileProblem::Truncated, std::string("file ends inside the ") + field);
    hash_ = fnv_update(hash_, static_cast<const uint8_t*>(out), n);
    pos_ += n;
  }
  uint32_t u32(const char* field) {
    uint8_t b[4];
    bytes(b, 4, field);
    return uint32_t{b[0]} | uint32_t{b[1]} << 8 | uint32_t{b[2]} << 16 | uint32_t{b[3]} << 24;
  }
  uint64_t u64(const char* field) {
    const uint64_t lo = u32(field);
    return lo | uint64_t{u32(field)} << 32;
  }
  uint64_t hash() const { return hash_; }
  uint64_t offset() const { return pos_; }

 private:
  std::filesystem::path file_;
  std::ifstream in_;
  uint64_t size_, pos_ = 0;
  uint64_t hash_ = kFnvOffset;
};

void floats_from_le(const uint8_t* b, float* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const uint32_t u = uint32_t{b[4 * i]} | uint32_t{b[4 * i + 1]} << 8 | uint32_t{b[4 * i + 2]} << 16 |
                       uint32_t{b[4 * i + 3]} << 24;
    std::memcpy(&out[i], &u, 4);
  }
}

}  // namespace

void save_dataset(const Dataset& d, const std::filesystem::path& file) {
  if (d.input_size() <= 0 || d.target_size() <= 0)
    throw DatasetFileError(file, DatasetFileProblem::WriteFailed, "dataset has no input/target size");
  StreamWriter w(file);
  w.bytes(kDatasetMagic, sizeof kDatasetMagic);
  w.u32(kDatasetFormatVersion);
  w.u32(static_cast<uint32_t>(d.input_size()));
  w.u32(static_cast<uint32_t>(d.target_size()));
  w.u64(d.size());
  w.u32(static_cast<uint32_t>(d.input_encoding()));
  const bool bytes = d.input_encoding() == InputEncoding::Unit8;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (bytes) {
      w.bytes(d.input_bytes(i), static_cast<std::size_t>(d.input_size()));
    } else {
      for (int j = 0; j < d.input_size(); ++j) w.f32(d.input_row(i)[j]);
    }
    for (int j = 0; j < d.target_size(); ++j) w.f32(d.target_row(i)[j]);
  }
  w.commit();
}

Dataset load_dataset(const std::filesystem::path& file) {
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(file, ec);
  if (ec) throw DatasetFileError(file, DatasetFileProblem::CannotOpen, "cannot open for reading: " + ec.message());
  StreamReader r(file, size);
  char magic[8];
  r.bytes(magic, 8, "magic");
  if (std::memcmp(magic, kDatasetMagic, 8) != 0)
    throw DatasetFileError(file, DatasetFileProblem::BadMagic, "the file does not start with \"CFNDATAS\"");
  const uint32_t version = r.u32("format version");
  if (version != 1 && version != kDatasetFormatVersion)
    throw DatasetFileError(file, DatasetFileProblem::WrongVersion,
                           "format version " + std::to_string(version) + ", this reader understands 1 and 2");
  const uint32_t in = r.u32("input size"), tg = r.u32("target size");
  const uint64_t count = r.u64("sample count");
  const uint32_t encoding = version == 1 ? 0 : r.u32("input encoding");
  if (in == 0 || tg == 0 || in > (1U << 24) || tg > (1U << 24) || count > (uint64_t{1} << 40) || encoding > 1)
    throw DatasetFileError(file, DatasetFileProblem::BadHeader,
                           "input size, target size, sample count or input encoding out of range");
  const uint64_t in_bytes = encoding == 1 ? uint64_t{in} : uint64_t{in} * 4;
  const uint64_t expected = r.offset() + count * (in_bytes + uint64_t{tg} * 4) + 8;
  if (size < expected)
    throw DatasetFileError(file, DatasetFileProblem::Truncated,
                           std::to_string(size) + " bytes, the header describes " + std::to_string(expected));
  if (size > expected)
    throw DatasetFileError(file, DatasetFileProblem::TrailingBytes,
                           std::to_string(size - expected) + " bytes after the checksum");
  Dataset d(static_cast<int>(in), static_cast<int>(tg), static_cast<InputEncoding>(encoding));
  d.reserve(count);
  std::vector<uint8_t> row(in_bytes + uint64_t{tg} * 4);
  std::vector<float> fin(encoding == 1 ? 0 : in), ftg(tg);
  for (uint64_t i = 0; i < count; ++i) {
    r.bytes(row.data(), row.size(), "samples");
    floats_from_le(row.data() + in_bytes, ftg.data(), tg);
    if (encoding == 1) {
      d.append_bytes(row.data(), ftg.data());
    } else {
      floats_from_le(row.data(), fin.data(), in);
      d.append(fin, ftg);
    }
  }
  const uint64_t computed = r.hash();
  if (computed != r.u64("checksum"))
    throw DatasetFileError(file, DatasetFileProblem::ChecksumMismatch,
                           "FNV-1a-64 of the contents does not match the stored checksum");
  return d;
}

}  // namespace cfn::learn
