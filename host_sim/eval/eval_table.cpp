#include "host_sim/eval/eval_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace cfn::eval {
namespace {

// A row's flown cells summed: the average columns and the seed groups both start from these.
struct RowSums {
  double score = 0, time_s = 0;
  int resets = 0, flown = 0;
};

RowSums sums_of(const EvalRow& r) {
  RowSums s;
  for (const auto& e : r.tracks) {
    if (!e.flown) continue;
    s.score += e.result.score();
    s.time_s += e.result.time_s;
    s.resets += e.result.resets;
    ++s.flown;
  }
  return s;
}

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
    for (const auto& e : r.tracks) {
      if (!e.flown) {
        o << " not flown: " << e.why_not << " |";
        continue;
      }
      o << " " << cell(e.result.score(), e.result.time_s, e.result.resets) << " |";
    }
    const RowSums sums = sums_of(r);
    if (sums.flown == static_cast<int>(t.tracks.size()) && sums.flown > 0) {
      std::snprintf(avg, sizeof avg, " %.1f %% | %.2f | %d |", 100.0 * sums.score / sums.flown, sums.time_s / sums.flown,
                    sums.resets);
      o << avg << "\n";
    } else {
      o << " n/a | n/a | n/a |\n";
    }
  }
  return o.str();
}

namespace {

// "name-s12" -> ("name", 12); "name · seed 12" -> ("name", 12); otherwise nullopt.
std::optional<std::pair<std::string, uint64_t>> seed_member(const std::string& policy) {
  for (const std::string suffix : {"-s", " · seed "}) {
    const std::size_t at = policy.rfind(suffix);
    if (at == std::string::npos || at == 0) continue;
    const std::string digits = policy.substr(at + suffix.size());
    if (digits.empty() || digits.size() > 18 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    return std::make_pair(policy.substr(0, at), static_cast<uint64_t>(std::stoull(digits)));
  }
  return std::nullopt;
}

struct SeedAverages {
  uint64_t seed = 0;
  double score = 0, time_s = 0;
  int resets = 0;
};

struct SeedGroups {
  std::vector<std::string> order;                               // by first row
  std::map<std::string, std::vector<SeedAverages>> flown;       // fully flown members, row order
  std::map<std::string, std::vector<std::string>> left_out;     // members with an unflown cell
};

SeedGroups seed_groups_of(const EvalTable& t) {
  SeedGroups g;
  for (const auto& r : t.rows) {
    const auto m = seed_member(r.policy);
    if (!m) continue;
    if (!g.flown.count(m->first)) g.order.push_back(m->first);
    auto& members = g.flown[m->first];
    const RowSums sums = sums_of(r);
    if (!r.why_not.empty() || t.tracks.empty() || sums.flown != static_cast<int>(t.tracks.size())) {
      g.left_out[m->first].push_back(r.policy);
      continue;
    }
    members.push_back(SeedAverages{m->second, sums.score / sums.flown, sums.time_s / sums.flown, sums.resets});
  }
  return g;
}

double mean_of(const std::vector<double>& v) {
  double sum = 0;
  for (const double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

double sample_sd(const std::vector<double>& v, double mean) {
  double var = 0;
  for (const double x : v) var += (x - mean) * (x - mean);
  return std::sqrt(var / (static_cast<double>(v.size()) - 1.0));
}

std::string joined(const std::vector<std::string>& parts) {
  std::string s;
  for (const auto& p : parts) s += (s.empty() ? "" : ", ") + p;
  return s;
}

std::string fixed(double v, const char* format) {
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

}  // namespace

std::string seed_group_markdown(const EvalTable& t, const std::vector<std::pair<std::string, std::string>>& pairs) {
  const SeedGroups g = seed_groups_of(t);
  std::ostringstream o;
  bool any = false;
  for (const auto& name : g.order) {
    const auto& members = g.flown.at(name);
    if (members.size() < 2) continue;
    if (!any) {
      o << "| seed group | seeds | average score per seed | mean score | sd | min | max | mean time (s) | resets per seed "
           "| mean resets |\n|---|---|---|---|---|---|---|---|---|---|\n";
      any = true;
    }
    std::vector<std::string> seeds, scores, resets_each;
    std::vector<double> score;
    double time = 0, resets = 0;
    for (const auto& a : members) {
      seeds.push_back(std::to_string(a.seed));
      scores.push_back(fixed(100.0 * a.score, "%.1f"));
      resets_each.push_back(std::to_string(a.resets));
      score.push_back(100.0 * a.score);
      time += a.time_s;
      resets += a.resets;
    }
    const double n = static_cast<double>(members.size()), mean = mean_of(score);
    o << "| " << name << " | " << joined(seeds) << " | " << joined(scores) << " % | " << fixed(mean, "%.1f") << " % | "
      << fixed(sample_sd(score, mean), "%.1f") << " | " << fixed(*std::min_element(score.begin(), score.end()), "%.1f")
      << " % | " << fixed(*std::max_element(score.begin(), score.end()), "%.1f") << " % | " << fixed(time / n, "%.2f")
      << " | " << joined(resets_each) << " | " << fixed(resets / n, "%.1f") << " |\n";
  }
  bool any_pair = false;
  for (const auto& [a_name, b_name] : pairs) {
    const auto ia = g.flown.find(a_name), ib = g.flown.find(b_name);
    std::vector<std::string> seeds, diffs, reset_diffs;
    std::vector<double> d;
    int ahead = 0, tied = 0, behind = 0;
    double reset_sum = 0;
    if (ia != g.flown.end() && ib != g.flown.end()) {
      for (const auto& a : ia->second) {
        for (const auto& b : ib->second) {
          if (a.seed != b.seed) continue;
          const double diff = 100.0 * (a.score - b.score);
          const std::string shown = fixed(diff, "%+.1f");
          seeds.push_back(std::to_string(a.seed));
          diffs.push_back(shown);
          d.push_back(diff);
          // Ahead or behind as the table shows it (to 0.1 point), so a tie reads as one.
          if (shown == "+0.0" || shown == "-0.0") ++tied;
          else if (diff > 0) ++ahead;
          else ++behind;
          reset_diffs.push_back(fixed(a.resets - b.resets, "%+.0f"));
          reset_sum += a.resets - b.resets;
        }
      }
    }
    if (!any_pair) {
      o << (any ? "\n" : "")
        << "| paired by seed: A − B | seeds | score difference per seed (points) | mean | sd | A ahead · tied · behind "
           "| resets difference per seed | mean |\n|---|---|---|---|---|---|---|---|\n";
      any_pair = true;
      any = true;
    }
    if (d.size() < 2) {
      o << "| " << a_name << " − " << b_name << " | fewer than two common fully flown seeds | — | — | — | — | — | — |\n";
      continue;
    }
    const double n = static_cast<double>(d.size()), mean = mean_of(d);
    o << "| " << a_name << " − " << b_name << " | " << joined(seeds) << " | " << joined(diffs) << " | "
      << fixed(mean, "%+.1f") << " | " << fixed(sample_sd(d, mean), "%.1f") << " | " << ahead << " · " << tied << " · "
      << behind << " | " << joined(reset_diffs) << " | " << fixed(reset_sum / n, "%+.1f") << " |\n";
  }
  if (!any) return "";
  for (const auto& name : g.order) {
    const auto it = g.left_out.find(name);
    if (it == g.left_out.end()) continue;
    o << "\nLeft out of " << name << " (a cell not flown):";
    for (const auto& p : it->second) o << " " << p;
    o << "\n";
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

void write_trajectory_sheet(const EvalTable& t, const std::filesystem::path& file) {
  constexpr int kTileW = 272, kTileH = 232, kLabelW = 200, kPad = 4;
  const int cols = static_cast<int>(t.tracks.size());
  const int rows = static_cast<int>(t.rows.size());
  cv::Mat sheet(rows * (kTileH + kPad) + kPad, kLabelW + cols * (kTileW + kPad) + kPad, CV_8UC3,
                cv::Scalar(255, 255, 255));
  auto grey_tile = [&](int r, int c, const std::string& why) {
    const cv::Rect box(kLabelW + kPad + c * (kTileW + kPad), kPad + r * (kTileH + kPad), kTileW, kTileH);
    sheet(box).setTo(cv::Scalar(225, 225, 225));
    const std::string text = why.size() > 40 ? why.substr(0, 37) + "..." : why;
    cv::putText(sheet, "not flown", box.tl() + cv::Point(8, 24), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    cv::putText(sheet, text, box.tl() + cv::Point(8, 44), cv::FONT_HERSHEY_SIMPLEX, 0.33, cv::Scalar(60, 60, 60), 1,
                cv::LINE_AA);
  };
  for (int r = 0; r < rows; ++r) {
    const EvalRow& row = t.rows[static_cast<std::size_t>(r)];
    // The row's label, in lines of at most 24 characters; OpenCV's fonts are ASCII, so the
    // table's "·" becomes "/".
    std::string label;
    for (std::size_t i = 0; i < row.policy.size(); ++i) {
      if (row.policy.compare(i, 2, "\xC2\xB7") == 0) {
        label += '/';
        ++i;
      } else {
        label += row.policy[i];
      }
    }
    int y = kPad + r * (kTileH + kPad) + kTileH / 2;
    while (!label.empty()) {
      std::size_t cut = std::min<std::size_t>(label.size(), 24);
      if (cut < label.size()) {
        const std::size_t space = label.rfind(' ', cut);
        if (space != std::string::npos && space > 0) cut = space;
      }
      cv::putText(sheet, label.substr(0, cut), cv::Point(kPad + 4, y), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      label = cut < label.size() ? label.substr(cut + (label[cut] == ' ')) : std::string();
      y += 20;
    }
    for (int c = 0; c < cols; ++c) {
      if (!row.why_not.empty()) {
        grey_tile(r, c, row.why_not);
        continue;
      }
      const EvalEntry& e = row.tracks[static_cast<std::size_t>(c)];
      if (!e.flown) {
        grey_tile(r, c, e.why_not);
        continue;
      }
      const cv::Mat plot = cv::imread(e.result.plot.string(), cv::IMREAD_COLOR);
      if (plot.empty()) throw std::runtime_error(e.result.plot.string() + ": cannot read the trajectory plot");
      // Fitted into the tile, its aspect kept, centred.
      const double f = std::min(static_cast<double>(kTileW) / plot.cols, static_cast<double>(kTileH) / plot.rows);
      const cv::Size size(std::max(1, static_cast<int>(plot.cols * f)), std::max(1, static_cast<int>(plot.rows * f)));
      cv::Mat tile;
      cv::resize(plot, tile, size, 0, 0, cv::INTER_AREA);
      tile.copyTo(sheet(cv::Rect(kLabelW + kPad + c * (kTileW + kPad) + (kTileW - size.width) / 2,
                                 kPad + r * (kTileH + kPad) + (kTileH - size.height) / 2, size.width, size.height)));
    }
  }
  if (!cv::imwrite(file.string(), sheet)) throw std::runtime_error(file.string() + ": cannot write the trajectory sheet");
}

}  // namespace cfn::eval
