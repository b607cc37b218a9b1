#include "host_sim/eval/learn_sweep.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <sstream>

namespace cfn::eval {

SweepAxis parse_axis(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos) throw JobFileError("--vary '" + text + "': expected NAME=V1,V2,...");
  SweepAxis a;
  a.name = text.substr(0, eq);
  const bool ok = !a.name.empty() && a.name[0] != '-' &&
                  a.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789-") == std::string::npos;
  if (!ok) {
    throw JobFileError("--vary '" + text + "': '" + a.name + "' is not a cfn learn option name (k2, lr, dropout, ...)");
  }
  std::string rest = text.substr(eq + 1);
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = rest.find(',', start);
    const std::string v = rest.substr(start, comma == std::string::npos ? comma : comma - start);
    if (v.empty()) throw JobFileError("--vary '" + text + "': an empty value");
    if (std::find(a.values.begin(), a.values.end(), v) != a.values.end()) {
      throw JobFileError("--vary '" + text + "': the value '" + v + "' twice");
    }
    a.values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return a;
}

Sweep::Sweep(std::vector<SweepAxis> axes, std::vector<uint64_t> seeds, const std::string& description,
             uint64_t extra_hash)
    : axes_(std::move(axes)), seeds_(std::move(seeds)) {
  if (seeds_.empty()) throw JobFileError("a sweep needs at least one seed");
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (axes_[i].name == axes_[j].name) throw JobFileError("--vary " + axes_[i].name + " is given twice");
    }
    if (axes_[i].name == "seed") throw JobFileError("--vary seed: give the seeds with --seeds");
  }
  configs_ = 1;
  for (const auto& a : axes_) configs_ *= a.values.size();
  for (std::size_t c = 0; c < configs_; ++c) {
    std::vector<std::pair<std::string, std::string>> settings;
    std::size_t rest = c;
    // The first axis outermost: its value changes slowest.
    std::vector<std::size_t> pick(axes_.size());
    for (std::size_t i = axes_.size(); i-- > 0;) {
      pick[i] = rest % axes_[i].values.size();
      rest /= axes_[i].values.size();
    }
    for (std::size_t i = 0; i < axes_.size(); ++i) settings.emplace_back(axes_[i].name, axes_[i].values[pick[i]]);
    for (const uint64_t s : seeds_) jobs_.push_back(SweepJob{jobs_.size(), c, settings, s});
  }
  uint64_t h = fnv1a(description, extra_hash);
  for (const auto& a : axes_) {
    h = fnv1a("axis " + a.name, h);
    for (const auto& v : a.values) h = fnv1a("=" + v, h);
  }
  for (const uint64_t s : seeds_) h = fnv1a("seed " + std::to_string(s), h);
  fingerprint_ = hex16(h);
}

std::string Sweep::config_label(std::size_t config) const {
  const auto& s = jobs_[config * seeds_.size()].settings;
  if (s.empty()) return "base";
  std::string o;
  for (const auto& [k, v] : s) o += (o.empty() ? "" : " ") + k + "=" + v;
  return o;
}

std::string Sweep::config_dir(std::size_t config) const {
  const auto& s = jobs_[config * seeds_.size()].settings;
  if (s.empty()) return "base";
  std::string o;
  for (const auto& [k, v] : s) o += (o.empty() ? "" : "_") + k + "-" + v;
  for (char& c : o) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '-' || c == '_';
    if (!ok) c = '_';
  }
  return o;
}

std::string Sweep::job_dir(const SweepJob& j) const {
  return config_dir(j.config) + "/seed-" + std::to_string(j.seed);
}

std::string Sweep::plan(const std::optional<Shard>& shard) const {
  std::size_t n = 0;
  for (const auto& j : jobs_) n += !shard || shard->owns(j.index);
  std::ostringstream o;
  o << "# cfn learn sweep plan: grid " << fingerprint_ << ", " << jobs_.size() << " jobs (" << configs_
    << " configurations × " << seeds_.size() << " seeds)";
  if (shard) o << "; shard " << shard->text() << " holds " << n << " of them";
  o << "\njob\tconfig\tseed\toutputs\n";
  for (const auto& j : jobs_) {
    if (shard && !shard->owns(j.index)) continue;
    o << join_fields({std::to_string(j.index), config_label(j.config), std::to_string(j.seed), job_dir(j)}) << "\n";
  }
  return o.str();
}

JobFile Sweep::job_file(const std::optional<Shard>& shard) const {
  JobFile f = job_file_header(kSweepKind, fingerprint_, jobs_.size(), shard, kSweepColumns);
  for (const auto& a : axes_) {
    std::vector<std::string> fields{a.name};
    fields.insert(fields.end(), a.values.begin(), a.values.end());
    f.meta.push_back("axis " + join_fields(fields));
  }
  std::string seeds;
  for (const uint64_t s : seeds_) seeds += (seeds.empty() ? "" : " ") + std::to_string(s);
  f.meta.push_back("seeds " + seeds);
  for (std::size_t c = 0; c < configs_; ++c) f.meta.push_back("config " + escape_field(config_label(c)));
  return f;
}

std::string format_sweep_result(const SweepResult& r) {
  return join_fields({std::to_string(r.index), r.config, std::to_string(r.seed), r.model, std::to_string(r.d_pid1),
                      std::to_string(r.d_pid2), std::to_string(r.flushes), std::to_string(r.adam_steps), exact(r.loss),
                      exact(r.score), exact(r.time_s), std::to_string(r.resets), std::to_string(r.full_tracks),
                      std::to_string(r.tracks)});
}

SweepResult parse_sweep_result(const std::string& line) {
  const auto f = split_fields(line);
  if (f.size() != 14) throw JobFileError("a sweep row has " + std::to_string(f.size()) + " fields, expected 14");
  const std::string what = "sweep job " + f[0];
  SweepResult r;
  r.index = static_cast<std::size_t>(parse_integer(f[0], what));
  r.config = f[1];
  r.seed = static_cast<uint64_t>(parse_integer(f[2], what + " seed"));
  r.model = f[3];
  r.d_pid1 = static_cast<std::size_t>(parse_integer(f[4], what + " d_pid1"));
  r.d_pid2 = static_cast<std::size_t>(parse_integer(f[5], what + " d_pid2"));
  r.flushes = static_cast<std::size_t>(parse_integer(f[6], what + " flushes"));
  r.adam_steps = static_cast<long>(parse_integer(f[7], what + " adam_steps"));
  r.loss = parse_double(f[8], what + " loss");
  r.score = parse_double(f[9], what + " score");
  r.time_s = parse_double(f[10], what + " time_s");
  r.resets = static_cast<int>(parse_integer(f[11], what + " resets"));
  r.full_tracks = static_cast<int>(parse_integer(f[12], what + " full_tracks"));
  r.tracks = static_cast<int>(parse_integer(f[13], what + " tracks"));
  return r;
}

std::string sweep_summary(const JobFile& merged) {
  std::vector<std::string> configs;
  for (const auto& m : merged.meta) {
    if (m.rfind("config ", 0) == 0) configs.push_back(unescape_field(m.substr(7)));
  }
  if (configs.empty() || merged.jobs % configs.size() != 0) throw JobFileError("the sweep file's configurations do not divide its jobs");
  if (merged.rows.size() != merged.jobs) throw JobFileError("the sweep file is not whole: merge its shards first");
  const std::size_t per = merged.jobs / configs.size();
  struct Acc {
    double score = 0, lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
    double time = 0, resets = 0, d = 0, flushes = 0, full = 0;
    int tracks = 0;
  };
  std::vector<Acc> acc(configs.size());
  for (const auto& [job, line] : merged.rows) {
    const SweepResult r = parse_sweep_result(line);
    if (r.config != configs[job / per]) {
      throw JobFileError("sweep job " + std::to_string(job) + " is '" + r.config + "', the grid has '" + configs[job / per] + "'");
    }
    Acc& a = acc[job / per];
    a.score += r.score / per;
    a.lo = std::min(a.lo, r.score);
    a.hi = std::max(a.hi, r.score);
    a.time += r.time_s / per;
    a.resets += static_cast<double>(r.resets) / per;
    a.d += static_cast<double>(r.d_pid1 + r.d_pid2) / per;
    a.flushes += static_cast<double>(r.flushes) / per;
    a.full += static_cast<double>(r.full_tracks) / per;
    a.tracks = r.tracks;
  }
  std::size_t best = 0;
  for (std::size_t c = 1; c < acc.size(); ++c) {
    if (acc[c].score > acc[best].score || (acc[c].score == acc[best].score && acc[c].time < acc[best].time)) best = c;
  }
  std::ostringstream o;
  o << "| configuration | seeds | mean score | lowest–highest | mean time (s) | mean resets | tracks with every gate "
       "| mean |D| | mean flushes | |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t c = 0; c < configs.size(); ++c) {
    const Acc& a = acc[c];
    char line[512];
    std::snprintf(line, sizeof line, "| %s | %zu | %.1f %% | %.1f–%.1f %% | %.2f | %.1f | %.1f of %d | %.0f | %.0f | %s |\n",
                  configs[c].c_str(), per, 100 * a.score, 100 * a.lo, 100 * a.hi, a.time, a.resets, a.full, a.tracks,
                  a.d, a.flushes, c == best && configs.size() > 1 ? "best" : "");
    o << line;
  }
  return o.str();
}

}  // namespace cfn::eval
