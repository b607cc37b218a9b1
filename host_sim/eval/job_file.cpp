#include "host_sim/eval/job_file.hpp"

#include "host_sim/eval/number_text.hpp"

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

namespace cfn::eval {

namespace fs = std::filesystem;

namespace {

// A run of 1..max_digits decimal digits, the whole of `s` (std::regex is avoided: GCC 12 warns
// inside <regex> under the sanitizers).
bool all_digits(std::string_view s, std::size_t max_digits) {
  if (s.empty() || s.size() > max_digits) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

// "<stem>-<K>-of-<N>.tsv"
bool is_shard_file_name(const std::string& name, const std::string& stem) {
  const std::string head = stem + "-", tail = ".tsv";
  if (name.size() <= head.size() + tail.size() || name.compare(0, head.size(), head) != 0 ||
      name.compare(name.size() - tail.size(), tail.size(), tail) != 0) {
    return false;
  }
  const std::string_view mid = std::string_view(name).substr(head.size(), name.size() - head.size() - tail.size());
  const std::size_t of = mid.find("-of-");
  return of != std::string_view::npos && all_digits(mid.substr(0, of), 9) && all_digits(mid.substr(of + 4), 9);
}

}  // namespace

Shard parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos || !all_digits(std::string_view(text).substr(0, slash), 9) ||
      !all_digits(std::string_view(text).substr(slash + 1), 9)) {
    throw JobFileError("--shard '" + text + "': expected K/N, the share K (from 0) of N shares");
  }
  Shard s{std::stoul(text.substr(0, slash)), std::stoul(text.substr(slash + 1))};
  if (s.n == 0) throw JobFileError("--shard '" + text + "': N must be at least 1");
  if (s.k >= s.n) {
    throw JobFileError("--shard '" + text + "': K counts from 0, so it must be below N (" + std::to_string(s.n) + ")");
  }
  return s;
}

uint64_t fnv1a(std::string_view bytes, uint64_t h) {
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

uint64_t fnv1a_file(const fs::path& file, uint64_t h) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return fnv1a("(absent)", h);
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    h = fnv1a(std::string_view(buf, static_cast<std::size_t>(in.gcount())), h);
  }
  return h;
}

std::string hex16(uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016" PRIx64, v);
  return b;
}

std::string escape_field(std::string_view s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '\\': o += "\\\\"; break;
      case '\t': o += "\\t"; break;
      case '\n': o += "\\n"; break;
      case '\r': o += "\\r"; break;
      default: o += c;
    }
  }
  return o;
}

std::string unescape_field(std::string_view s) {
  std::string o;
  o.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '\\' || i + 1 == s.size()) {
      o += s[i];
      continue;
    }
    const char c = s[++i];
    o += c == 't' ? '\t' : c == 'n' ? '\n' : c == 'r' ? '\r' : c;
  }
  return o;
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t tab = line.find('\t', start);
    out.push_back(unescape_field(std::string_view(line).substr(start, tab == std::string::npos ? tab : tab - start)));
    if (tab == std::string::npos) return out;
    start = tab + 1;
  }
}

std::string join_fields(const std::vector<std::string>& fields) {
  std::string o;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) o += '\t';
    o += escape_field(fields[i]);
  }
  return o;
}

std::string exact(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

double parse_double(const std::string& s, const std::string& what) {
  const std::optional<double> v = parse_whole_double(s);
  if (!v) throw JobFileError(what + ": '" + s + "' is not a number");
  return *v;
}

long long parse_integer(const std::string& s, const std::string& what) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) {
    throw JobFileError(what + ": '" + s + "' is not an integer");
  }
  return v;
}

JobFile job_file_header(const std::string& kind, const std::string& grid, std::size_t jobs,
                        const std::optional<Shard>& shard, std::string columns) {
  JobFile f;
  f.kind = kind;
  f.grid = grid;
  f.jobs = jobs;
  f.shard = shard;
  f.columns = std::move(columns);
  return f;
}

std::string format_job_file(const JobFile& f) {
  std::ostringstream o;
  o << "# " << f.kind << " 1\n# grid " << f.grid << " jobs " << f.jobs << "\n";
  if (f.shard) o << "# shard " << f.shard->text() << "\n";
  for (const auto& m : f.meta) o << "# " << m << "\n";
  o << f.columns << "\n";
  for (const auto& [index, line] : f.rows) o << line << "\n";
  o << "# end " << f.rows.size() << "\n";
  return o.str();
}

void write_job_file(const JobFile& f, const fs::path& file) {
  if (!file.parent_path().empty()) fs::create_directories(file.parent_path());
  const fs::path partial = file.string() + ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out || !(out << format_job_file(f)) || !out.flush()) {
      throw JobFileError(partial.string() + ": cannot write");
    }
  }
  fs::rename(partial, file);
}

JobFile read_job_file(const fs::path& file, const std::string& kind) {
  const std::string name = file.string();
  auto fail = [&](int line, const std::string& what) -> JobFileError {
    return JobFileError(name + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what);
  };
  std::ifstream in(file, std::ios::binary);
  if (!in) throw fail(0, "cannot open");
  JobFile f;
  std::string line;
  int n = 0;
  auto next = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++n;
    return true;
  };
  if (!next() || line != "# " + kind + " 1") throw fail(1, "not a '" + kind + "' job file (first line)");
  f.kind = kind;
  {
    // "# grid <16 lowercase hex digits> jobs <n>"
    const bool ok = next() && line.size() >= 30 && line.compare(0, 7, "# grid ") == 0 &&
                    line.find_first_not_of("0123456789abcdef", 7) == 23 && line.compare(23, 6, " jobs ") == 0 &&
                    all_digits(std::string_view(line).substr(29), 12);
    if (!ok) throw fail(2, "expected '# grid <fingerprint> jobs <n>'");
    f.grid = line.substr(7, 16);
    f.jobs = std::stoull(line.substr(29));
  }
  // Header lines up to the column line.
  for (;;) {
    if (!next()) throw fail(n, "ends inside the header (no column line)");
    if (line.rfind("# ", 0) != 0) break;
    if (line.rfind("# shard ", 0) == 0 && !f.shard && f.meta.empty()) {
      try {
        f.shard = parse_shard(line.substr(8));
      } catch (const JobFileError& e) {
        throw fail(n, e.what());
      }
      continue;
    }
    f.meta.push_back(line.substr(2));
  }
  f.columns = line;
  bool ended = false;
  while (next()) {
    if (ended) throw fail(n, "text after the end line");
    if (line.rfind("# end ", 0) == 0) {
      const long long count = parse_integer(line.substr(6), name + ":" + std::to_string(n) + ": end line");
      if (count != static_cast<long long>(f.rows.size())) {
        throw fail(n, "the end line counts " + std::to_string(count) + " rows, the file has " +
                          std::to_string(f.rows.size()));
      }
      ended = true;
      continue;
    }
    const std::size_t tab = line.find('\t');
    const long long index = parse_integer(line.substr(0, tab), name + ":" + std::to_string(n) + ": job index");
    if (index < 0 || static_cast<std::size_t>(index) >= f.jobs) {
      throw fail(n, "job " + std::to_string(index) + " is outside the grid (0.." + std::to_string(f.jobs - 1) + ")");
    }
    const auto job = static_cast<std::size_t>(index);
    if (f.shard && !f.shard->owns(job)) {
      throw fail(n, "job " + std::to_string(job) + " does not belong to shard " + f.shard->text());
    }
    if (!f.rows.emplace(job, line).second) throw fail(n, "job " + std::to_string(job) + " appears twice");
  }
  if (!ended) throw fail(n, "no end line: the task that wrote it did not finish");
  return f;
}

fs::path shard_file_name(const fs::path& dir, const std::string& stem, Shard s) {
  return dir / (stem + "-" + std::to_string(s.k) + "-of-" + std::to_string(s.n) + ".tsv");
}

bool shard_done(const fs::path& file, const std::string& kind, const std::string& grid, Shard s) {
  if (!fs::exists(file)) return false;
  try {
    const JobFile f = read_job_file(file, kind);
    return f.grid == grid && f.shard && f.shard->k == s.k && f.shard->n == s.n;
  } catch (const JobFileError&) {
    return false;
  }
}

ShardScan scan_shards(const fs::path& dir, const std::string& stem, const std::string& kind) {
  ShardScan scan;
  if (!fs::is_directory(dir)) throw JobFileError(dir.string() + ": not a folder");
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && is_shard_file_name(e.path().filename().string(), stem)) scan.files.push_back(e.path());
  }
  std::sort(scan.files.begin(), scan.files.end());
  if (scan.files.empty()) {
    throw JobFileError(dir.string() + ": no shard files (" + stem + "-K-of-N.tsv): did any task run?");
  }
  std::vector<fs::path> complete_files;  // the path of each complete[i]
  for (const auto& file : scan.files) {
    try {
      scan.complete.push_back(read_job_file(file, kind));
      complete_files.push_back(file);
    } catch (const JobFileError& e) {
      scan.broken.push_back(e.what());
    }
  }
  if (scan.complete.empty()) {
    std::string why = dir.string() + ": no complete shard file:";
    for (const auto& b : scan.broken) why += "\n  " + b;
    throw JobFileError(why);
  }
  const JobFile& first = scan.complete.front();
  std::set<std::size_t> ns;
  for (std::size_t i = 0; i < scan.complete.size(); ++i) {
    const JobFile& f = scan.complete[i];
    const std::string pair = complete_files.front().filename().string() + " and " + complete_files[i].filename().string();
    if (!f.shard) throw JobFileError(complete_files[i].string() + ": a shard file without its shard line");
    ns.insert(f.shard->n);
    if (f.grid != first.grid || f.jobs != first.jobs) {
      throw JobFileError(dir.string() + ": " + pair + " are of different grids (" + first.grid + ", " +
                         std::to_string(first.jobs) + " jobs; " + f.grid + ", " + std::to_string(f.jobs) +
                         " jobs): the tasks ran different commands, or inputs changed between them");
    }
    if (f.meta != first.meta || f.columns != first.columns) {
      throw JobFileError(dir.string() + ": " + pair + " disagree on the grid's header lines");
    }
  }
  std::map<std::size_t, std::size_t> holder;  // job -> index into complete[]
  for (std::size_t i = 0; i < scan.complete.size(); ++i) {
    for (const auto& row : scan.complete[i].rows) {
      auto [it, fresh] = holder.emplace(row.first, i);
      if (!fresh) {
        scan.duplicates.push_back("job " + std::to_string(row.first) + " in " +
                                  complete_files[it->second].filename().string() + " and " +
                                  complete_files[i].filename().string());
      }
    }
  }
  std::set<std::pair<std::size_t, std::size_t>> missing;  // (n, k)
  for (std::size_t job = 0; job < first.jobs; ++job) {
    if (holder.count(job)) continue;
    scan.missing_jobs.push_back(job);
    if (ns.size() == 1) missing.insert({*ns.begin(), job % *ns.begin()});
  }
  for (const auto& [n, k] : missing) scan.missing_shards.push_back(Shard{k, n});
  return scan;
}

std::string array_list(const std::vector<Shard>& shards) {
  std::string o;
  for (const auto& s : shards) o += (o.empty() ? "" : ",") + std::to_string(s.k);
  return o;
}

JobFile merge_shards(const ShardScan& scan) {
  std::string why;
  for (const auto& b : scan.broken) why += "\n  " + b;
  if (!scan.missing_jobs.empty()) {
    std::string jobs;
    for (std::size_t i = 0; i < scan.missing_jobs.size() && i < 20; ++i) {
      jobs += (i ? ", " : "") + std::to_string(scan.missing_jobs[i]);
    }
    if (scan.missing_jobs.size() > 20) jobs += ", ...";
    why += "\n  " + std::to_string(scan.missing_jobs.size()) + " job(s) in no complete shard file: " + jobs;
    if (!scan.missing_shards.empty()) {
      why += "\n  re-run shard(s) " + array_list(scan.missing_shards) + " of " +
             std::to_string(scan.missing_shards.front().n) + " (sbatch --array=" + array_list(scan.missing_shards) + ")";
    } else {
      why += "\n  (the shard files are of different N: remove the stale ones)";
    }
  }
  for (const auto& d : scan.duplicates) why += "\n  duplicated: " + d;
  if (!why.empty()) throw JobFileError("cannot merge:" + why);
  JobFile merged = scan.complete.front();
  merged.shard.reset();
  merged.rows.clear();
  for (const JobFile& f : scan.complete) merged.rows.insert(f.rows.begin(), f.rows.end());
  return merged;
}

}  // namespace cfn::eval
