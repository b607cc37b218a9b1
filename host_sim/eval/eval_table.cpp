#include "host_sim/eval/eval_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace cfn::eval {
namespace {

std::string cell(double score, double time_s, int resets) {
  char b[64];
  std::snprintf(b, sizeof b, "%.0f %% · %.2f s · %d", 100.0 * score, time_s, resets);
  return b;
}

// time_us -> position, from a flight log CSV (time_s,x_m,y_m,z_m,...).
std::map<long long, Eigen::Vector3d> read_positions(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open the flight log");
  std::map<long long, Eigen::Vector3d> out;
  std::string line;
  std::getline(in, line);
  if (line.rfind("time_s,x_m,y_m,z_m", 0) != 0) throw std::runtime_error(file.string() + ": not a flight log (header)");
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double v[4];
    char comma = 0;
    if (!(s >> v[0] >> comma >> v[1] >> comma >> v[2] >> comma >> v[3])) {
      throw std::runtime_error(file.string() + ":" + std::to_string(n) + ": not a flight log row");
    }
    out[std::llround(v[0] * 1e6)] = {v[1], v[2], v[3]};
  }
  return out;
}

}  // namespace

std::string eval_markdown(const EvalTable& t) {
  std::ostringstream o;
  o << "| policy |";
  for (const auto& name : t.tracks) o << " " << name << " |";
  o << " average score | average time (s) | resets |\n|---|";
  for (std::size_t i = 0; i < t.tracks.size() + 3; ++i) o << "---|";
  o << "\n| reference (time-optimal, centerline) |";
  double ref_sum = 0;
  for (std::size_t i = 0; i < t.tracks.size(); ++i) {
    o << " " << cell(1.0, t.reference_time_s[i], 0) << " |";
    ref_sum += t.reference_time_s[i];
  }
  char avg[96];
  std::snprintf(avg, sizeof avg, " 100 %% | %.2f | 0 |", t.tracks.empty() ? 0.0 : ref_sum / static_cast<double>(t.tracks.size()));
  o << avg << "\n";
  for (const auto& r : t.rows) {
    o << "| " << r.policy << " |";
    if (!r.why_not.empty()) {
      o << " not flown: " << r.why_not << " |";
      for (std::size_t i = 1; i < t.tracks.size(); ++i) o << " — |";
      o << " — | — | — |\n";
      continue;
    }
    double score = 0, time = 0;
    int resets = 0, flown = 0;
    for (const auto& e : r.tracks) {
      if (!e.flown) {
        o << " not flown: " << e.why_not << " |";
        continue;
      }
      o << " " << cell(e.result.score(), e.result.time_s, e.result.resets) << " |";
      score += e.result.score();
      time += e.result.time_s;
      resets += e.result.resets;
      ++flown;
    }
    if (flown == static_cast<int>(t.tracks.size()) && flown > 0) {
      std::snprintf(avg, sizeof avg, " %.1f %% | %.2f | %d |", 100.0 * score / flown, time / flown, resets);
      o << avg << "\n";
    } else {
      o << " n/a | n/a | n/a |\n";
    }
  }
  return o.str();
}

TrajectoryDeviation trajectory_deviation(const std::filesystem::path& log_a, const std::filesystem::path& log_b) {
  const auto a = read_positions(log_a), b = read_positions(log_b);
  TrajectoryDeviation d;
  double sq = 0;
  std::size_t n = 0;
  long long last = 0;
  for (const auto& [t, p] : a) {
    const auto it = b.find(t);
    if (it == b.end()) continue;
    const double e = (p - it->second).norm();
    sq += e * e;
    d.max_m = std::max(d.max_m, e);
    if (e > 1.0 && d.apart_1m_s < 0) d.apart_1m_s = static_cast<double>(t) * 1e-6;
    last = std::max(last, t);
    ++n;
  }
  if (n == 0) throw std::runtime_error(log_a.string() + " and " + log_b.string() + ": no common time");
  d.rms_m = std::sqrt(sq / static_cast<double>(n));
  d.common_s = static_cast<double>(last) * 1e-6;
  return d;
}

}  // namespace cfn::eval
