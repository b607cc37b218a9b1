// Progress of a long command on a terminal: what, how far, how fast. Silent when stderr is
// not a terminal (CI, pipes), so logs stay clean.
#pragma once

#include <chrono>
#include <string>

namespace cfn::eval {

class Progress {
 public:
  explicit Progress(std::string what);
  ~Progress();
  // Redraws at most ~10 times a second. `status` is the part after the name.
  void update(const std::string& status);
  void finish();
  bool enabled() const { return enabled_; }

 private:
  std::string what_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_;
};

// Wall-clock seconds since `start`; used only for progress and benchmarks, never for results.
double seconds_since(std::chrono::steady_clock::time_point start);

}  // namespace cfn::eval
