#include "host_sim/learn/dataset.hpp"

#include <algorithm>
#include <cstring>

#include "host_sim/learn/binary_io.hpp"
#include "host_sim/learn/model.hpp"

namespace cfn::learn {

namespace {
constexpr char kDatasetMagic[8] = {'C', 'F', 'N', 'D', 'A', 'T', 'A', 'S'};
constexpr uint32_t kDatasetFormatVersion = 1;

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

Dataset::Dataset(int input_size, int target_size) : input_size_(input_size), target_size_(target_size) {
  if (input_size <= 0 || target_size <= 0)
    throw std::invalid_argument("Dataset: input_size and target_size must be positive");
}

void Dataset::append(const Eigen::Ref<const Eigen::VectorXf>& input, const Eigen::Ref<const Eigen::VectorXf>& target) {
  if (input.size() != input_size_ || target.size() != target_size_)
    throw std::invalid_argument("Dataset::append: sample has " + std::to_string(input.size()) + " inputs / " +
                                std::to_string(target.size()) + " targets, the dataset holds " +
                                std::to_string(input_size_) + " / " + std::to_string(target_size_));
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
  if (other.input_size_ != input_size_ || other.target_size_ != target_size_)
    throw std::invalid_argument("Dataset::append: datasets differ in input or target size");
  inputs_.insert(inputs_.end(), other.inputs_.begin(), other.inputs_.end());
  targets_.insert(targets_.end(), other.targets_.begin(), other.targets_.end());
  count_ += other.count_;
}

void Dataset::reserve(std::size_t samples) {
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
std::vector<std::size_t> all_rows(std::size_t n) {
  std::vector<std::size_t> rows(n);
  for (std::size_t i = 0; i < n; ++i) rows[i] = i;
  return rows;
}
}  // namespace

Eigen::MatrixXf Dataset::gather_inputs(const std::vector<std::size_t>& rows) const {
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

void save_dataset(const Dataset& d, const std::filesystem::path& file) {
  if (d.input_size() <= 0 || d.target_size() <= 0)
    throw DatasetFileError(file, DatasetFileProblem::WriteFailed, "dataset has no input/target size");
  detail::ByteWriter w;
  w.bytes(kDatasetMagic, sizeof kDatasetMagic);
  w.u32(kDatasetFormatVersion);
  w.u32(static_cast<uint32_t>(d.input_size()));
  w.u32(static_cast<uint32_t>(d.target_size()));
  w.u64(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    for (int j = 0; j < d.input_size(); ++j) w.f32(d.input_row(i)[j]);
    for (int j = 0; j < d.target_size(); ++j) w.f32(d.target_row(i)[j]);
  }
  w.checksum();
  const std::string err = detail::write_file_atomically(file, w.data());
  if (!err.empty()) throw DatasetFileError(file, DatasetFileProblem::WriteFailed, err);
}

Dataset load_dataset(const std::filesystem::path& file) {
  std::string io_error;
  const std::vector<uint8_t> data = detail::read_whole_file(file, &io_error);
  if (!io_error.empty()) throw DatasetFileError(file, DatasetFileProblem::CannotOpen, io_error);
  detail::ByteReader r(data.data(), data.size());
  try {
    char magic[8];
    r.bytes(magic, 8, "magic");
    if (std::memcmp(magic, kDatasetMagic, 8) != 0)
      throw DatasetFileError(file, DatasetFileProblem::BadMagic, "the file does not start with \"CFNDATAS\"");
    const uint32_t version = r.u32("format version");
    if (version != kDatasetFormatVersion)
      throw DatasetFileError(file, DatasetFileProblem::WrongVersion,
                             "format version " + std::to_string(version) + ", this reader understands 1");
    const uint32_t in = r.u32("input size"), tg = r.u32("target size");
    const uint64_t count = r.u64("sample count");
    if (in == 0 || tg == 0 || in > (1U << 24) || tg > (1U << 24) || count > (uint64_t{1} << 40))
      throw DatasetFileError(file, DatasetFileProblem::BadHeader, "input size, target size or sample count out of range");
    const uint64_t expected = r.offset() + count * (uint64_t{in} + tg) * 4 + 8;
    if (data.size() < expected)
      throw DatasetFileError(file, DatasetFileProblem::Truncated,
                             std::to_string(data.size()) + " bytes, the header describes " + std::to_string(expected));
    if (data.size() > expected)
      throw DatasetFileError(file, DatasetFileProblem::TrailingBytes,
                             std::to_string(data.size() - expected) + " bytes after the checksum");
    detail::ByteReader tail(data.data() + data.size() - 8, 8);
    if (detail::fnv1a64(data.data(), data.size() - 8) != tail.u64("checksum"))
      throw DatasetFileError(file, DatasetFileProblem::ChecksumMismatch,
                             "FNV-1a-64 of the contents does not match the stored checksum");
    Dataset d(static_cast<int>(in), static_cast<int>(tg));
    d.reserve(count);
    Eigen::VectorXf vin(in), vtg(tg);
    for (uint64_t i = 0; i < count; ++i) {
      for (uint32_t j = 0; j < in; ++j) vin[j] = r.f32("inputs");
      for (uint32_t j = 0; j < tg; ++j) vtg[j] = r.f32("targets");
      d.append(vin, vtg);
    }
    return d;
  } catch (const detail::Truncated& t) {
    throw DatasetFileError(file, DatasetFileProblem::Truncated, "file ends inside the " + t.field);
  }
}

}  // namespace cfn::learn
