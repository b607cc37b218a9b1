// In-memory training sets: one input row and one target row per sample (the same row layout
// Model::forward takes), stored contiguously so appending is amortised O(1).
// Inputs are stored either as float32 or, for camera frames, as uint8 bytes b that stand for
// the value b / 255 (InputEncoding::Unit8): a quarter of the memory, and the exact values the
// int8 network sees. Targets are always float32.
// Dataset files use the model-file style (docs/model-format.md, "Dataset files"); they are
// written and read in chunks, so a file never sits in memory beside its Dataset.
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

// How a dataset stores its inputs (the file stores the same).
enum class InputEncoding : uint32_t {
  Float32 = 0,  // the value itself
  Unit8 = 1,    // one byte b per value, standing for b / 255 (camera frames)
};

// The value a Unit8 byte stands for: every float forward pass on a camera frame reads this.
inline float unit8_value(uint8_t b) { return static_cast<float>(b) / 255.0f; }

class Dataset {
 public:
  Dataset() = default;
  // Both sizes must be positive (std::invalid_argument).
  Dataset(int input_size, int target_size, InputEncoding encoding = InputEncoding::Float32);

  // Lengths must equal input_size() / target_size() (std::invalid_argument otherwise).
  // Float inputs need a Float32 dataset; bytes (append_bytes) a Unit8 one.
  void append(const Eigen::Ref<const Eigen::VectorXf>& input, const Eigen::Ref<const Eigen::VectorXf>& target);
  void append(const std::vector<float>& input, const std::vector<float>& target);
  // Appends every row of inputs / targets (rows = samples).
  void append_rows(const Eigen::MatrixXf& inputs, const Eigen::MatrixXf& targets);
  void append(const Dataset& other);  // same sizes and encoding
  // Unit8 datasets: input_size() bytes and target_size() floats.
  void append_bytes(const uint8_t* input, const float* target);
  // The listed rows, in that order, as a new dataset of the same encoding.
  Dataset subset(const std::vector<std::size_t>& rows) const;
  void reserve(std::size_t samples);

  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  int input_size() const { return input_size_; }
  int target_size() const { return target_size_; }
  InputEncoding input_encoding() const { return encoding_; }

  // Rows listed (in that order) as matrices, rows = samples.
  Eigen::MatrixXf gather_inputs(const std::vector<std::size_t>& rows) const;
  Eigen::MatrixXf gather_targets(const std::vector<std::size_t>& rows) const;
  Eigen::MatrixXf inputs() const;   // all samples
  Eigen::MatrixXf targets() const;
  // Float32 datasets only (nullptr otherwise).
  const float* input_row(std::size_t i) const {
    return encoding_ == InputEncoding::Float32 ? inputs_.data() + i * static_cast<std::size_t>(input_size_) : nullptr;
  }
  // Unit8 datasets only (nullptr otherwise).
  const uint8_t* input_bytes(std::size_t i) const {
    return encoding_ == InputEncoding::Unit8 ? bytes_.data() + i * static_cast<std::size_t>(input_size_) : nullptr;
  }
  const float* target_row(std::size_t i) const { return targets_.data() + i * static_cast<std::size_t>(target_size_); }

 private:
  int input_size_ = 0, target_size_ = 0;
  InputEncoding encoding_ = InputEncoding::Float32;
  std::size_t count_ = 0;
  std::vector<float> inputs_, targets_;  // row-major; inputs_ empty for Unit8
  std::vector<uint8_t> bytes_;           // Unit8 inputs, row-major
};

// A permutation of 0..n-1 (Fisher-Yates, SplitMix64 from seed): the same on every platform.
std::vector<std::size_t> shuffled_order(std::size_t n, uint64_t seed);

// The shuffled order cut into mini-batches of `batch` samples; the last may be smaller.
std::vector<std::vector<std::size_t>> minibatches(std::size_t n, int batch, uint64_t seed);

void save_dataset(const Dataset& dataset, const std::filesystem::path& file);
Dataset load_dataset(const std::filesystem::path& file);

}  // namespace cfn::learn
