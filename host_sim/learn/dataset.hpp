// In-memory training sets: one input row and one target row per sample (the same row layout
// Model::forward takes), stored contiguously so appending is amortised O(1).
// Dataset files use the model-file style (docs/model-format.md, "Dataset files").
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace cfn::learn {

enum class DatasetFileProblem { CannotOpen, WriteFailed, BadMagic, WrongVersion, Truncated, TrailingBytes,
                                BadHeader, ChecksumMismatch };

// what(): "<file>: <problem>: <detail>".
class DatasetFileError : public std::runtime_error {
 public:
  DatasetFileError(std::filesystem::path file, DatasetFileProblem problem, const std::string& detail);
  const std::filesystem::path& file() const { return file_; }
  DatasetFileProblem problem() const { return problem_; }

 private:
  std::filesystem::path file_;
  DatasetFileProblem problem_;
};

class Dataset {
 public:
  Dataset() = default;
  Dataset(int input_size, int target_size);  // both must be positive (std::invalid_argument)

  // Lengths must equal input_size() / target_size() (std::invalid_argument otherwise).
  void append(const Eigen::Ref<const Eigen::VectorXf>& input, const Eigen::Ref<const Eigen::VectorXf>& target);
  void append(const std::vector<float>& input, const std::vector<float>& target);
  // Appends every row of inputs / targets (rows = samples).
  void append_rows(const Eigen::MatrixXf& inputs, const Eigen::MatrixXf& targets);
  void append(const Dataset& other);
  void reserve(std::size_t samples);

  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  int input_size() const { return input_size_; }
  int target_size() const { return target_size_; }

  // Rows listed (in that order) as matrices, rows = samples.
  Eigen::MatrixXf gather_inputs(const std::vector<std::size_t>& rows) const;
  Eigen::MatrixXf gather_targets(const std::vector<std::size_t>& rows) const;
  Eigen::MatrixXf inputs() const;   // all samples
  Eigen::MatrixXf targets() const;
  const float* input_row(std::size_t i) const { return inputs_.data() + i * static_cast<std::size_t>(input_size_); }
  const float* target_row(std::size_t i) const { return targets_.data() + i * static_cast<std::size_t>(target_size_); }

 private:
  int input_size_ = 0, target_size_ = 0;
  std::size_t count_ = 0;
  std::vector<float> inputs_, targets_;  // row-major
};

// A permutation of 0..n-1 (Fisher-Yates, SplitMix64 from seed): the same on every platform.
std::vector<std::size_t> shuffled_order(std::size_t n, uint64_t seed);

// The shuffled order cut into mini-batches of `batch` samples; the last may be smaller.
std::vector<std::vector<std::size_t>> minibatches(std::size_t n, int batch, uint64_t seed);

void save_dataset(const Dataset& dataset, const std::filesystem::path& file);
Dataset load_dataset(const std::filesystem::path& file);

}  // namespace cfn::learn
