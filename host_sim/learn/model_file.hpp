// Model files: a versioned, checksummed binary format (docs/model-format.md).
// Saving is atomic (temporary file, then rename), so a reader never sees a partial file under
// the final name. Loading checks the file against the spec the caller expects.
#pragma once

#include <array>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "host_sim/learn/model.hpp"

namespace cfn::learn {

inline constexpr char kModelMagic[8] = {'C', 'F', 'N', 'M', 'O', 'D', 'E', 'L'};
inline constexpr uint32_t kModelFormatVersion = 1;

enum class ModelFileProblem {
  CannotOpen,
  WriteFailed,
  BadMagic,
  WrongVersion,
  Truncated,
  TrailingBytes,
  BadHeader,         // a header field out of range (e.g. zero layers, negative size)
  ChecksumMismatch,
  NameMismatch,      // the network name differs from the one asked for
  ShapeMismatch,     // layer count or a layer's shape differs from the expected spec
};

const char* to_string(ModelFileProblem problem);

// what(): "<file>: <problem>: <detail>", e.g. "m.cfnmodel: shape mismatch: layer 2 out_c is
// 24 in the file, the spec expects 28".
class ModelFileError : public std::runtime_error {
 public:
  ModelFileError(std::filesystem::path file, ModelFileProblem problem, const std::string& detail);
  const std::filesystem::path& file() const { return file_; }
  ModelFileProblem problem() const { return problem_; }

 private:
  std::filesystem::path file_;
  ModelFileProblem problem_;
};

void save_model(const Model& model, const std::filesystem::path& file);
void save_model(const End2EndModel& model, const std::filesystem::path& file);

// expected_name empty = any name.
Model load_model(const std::filesystem::path& file, const std::vector<spec::Layer>& expected,
                 const std::string& expected_name = "");
template <std::size_t N>
Model load_model(const std::filesystem::path& file, const std::array<spec::Layer, N>& expected,
                 const std::string& expected_name = "") {
  return load_model(file, std::vector<spec::Layer>(expected.begin(), expected.end()), expected_name);
}

End2EndModel load_end2end(const std::filesystem::path& file, const std::vector<spec::Layer>& trunk,
                          const std::vector<spec::Layer>& head, const std::string& expected_name = "end2end");
template <std::size_t T, std::size_t H>
End2EndModel load_end2end(const std::filesystem::path& file, const std::array<spec::Layer, T>& trunk,
                          const std::array<spec::Layer, H>& head) {
  return load_end2end(file, std::vector<spec::Layer>(trunk.begin(), trunk.end()),
                      std::vector<spec::Layer>(head.begin(), head.end()));
}

// The lower level both of the above use: the weights as stored, checked against `expected`.
NetworkWeights read_model_file(const std::filesystem::path& file, const std::vector<spec::Layer>& expected,
                               const std::string& expected_name = "");
void write_model_file(const NetworkWeights& weights, const std::vector<spec::Layer>& layers,
                      const std::filesystem::path& file);

}  // namespace cfn::learn
