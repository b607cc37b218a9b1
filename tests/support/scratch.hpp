// Scratch files for a host test process.
//
// Every path a test writes lies in a folder of the process's own, made by mkdtemp under the
// system's temporary folder. Fixed names there are shared by whatever else runs at the same
// time: the host and the sanitizer suites under `make -j test`, two checkouts' suites, or ctest
// running two tests of one binary (each test is its own process). One process then deletes or
// rewrites what the other is reading, and a test fails for no fault of the code it tests.
//
// The folder is removed when the process exits. If a test failed it is kept, and its path is
// printed to stderr, so the outputs can be looked at.
#pragma once

#include <gtest/gtest.h>

#include <stdlib.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

namespace cfn::test_support {

namespace detail {

class ScratchRoot {
 public:
  ScratchRoot() {
    std::string pattern = (std::filesystem::temp_directory_path() / "cfn-test-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + pattern);
    path_ = pattern;
  }
  ~ScratchRoot() {
    if (::testing::UnitTest::GetInstance()->Failed()) {
      std::fprintf(stderr, "scratch files of the failed test kept in %s\n", path_.c_str());
      return;
    }
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchRoot(const ScratchRoot&) = delete;
  ScratchRoot& operator=(const ScratchRoot&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline const std::filesystem::path& scratch_root() {
  static const ScratchRoot root;
  return root.path();
}

}  // namespace detail

// `name` in this process's scratch folder; nothing is created.
inline std::filesystem::path scratch_path(const std::string& name) { return detail::scratch_root() / name; }

// The folder `name` in this process's scratch folder, empty: removed if it was there, then made.
inline std::filesystem::path fresh_scratch_dir(const std::string& name) {
  const std::filesystem::path d = scratch_path(name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace cfn::test_support
