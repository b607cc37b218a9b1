// Grids of independent jobs (the cells of `cfn eval`, the configurations × seeds of a `cfn learn`
// sweep) split into shards for a cluster's job array, and the job files that carry their result
// rows (docs/cluster.md). A job's row depends only on the job, never on which shard ran it, so the
// rows of N shard files merged in job order are byte for byte the rows of a single run.
//
// A job file is text, one row per line, tab-separated fields:
//
//   # <kind> 1                     the file's kind and format version
//   # grid <16 hex digits> jobs <n> the grid's fingerprint (what the jobs are) and its size
//   # shard <K>/<N>                 shard files only: the share this file holds
//   # <meta line> ...               the grid's own header lines (the same in every shard)
//   <column names>
//   <job index> <fields> ...        one row per job of the share, in job order
//   # end <rows>                    written last: a file without it is a task that did not finish
//
// Files are written to a temporary name and renamed, so a file under the final name is whole.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace cfn::eval {

class JobFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One share of a grid: job i belongs to shard i mod N (round robin, so that long and short jobs
// spread over the shards). K counts from 0, as Slurm's SLURM_ARRAY_TASK_ID does.
struct Shard {
  std::size_t k = 0, n = 1;
  bool owns(std::size_t job) const { return job % n == k; }
  std::string text() const { return std::to_string(k) + "/" + std::to_string(n); }
};

// "K/N" with 0 <= K < N. Throws JobFileError naming what is wrong.
Shard parse_shard(const std::string& text);

// 64-bit FNV-1a, for grid fingerprints (not security).
uint64_t fnv1a(std::string_view bytes, uint64_t h = 14695981039346656037ull);
// FNV-1a of a file's bytes; "absent" hashes as a marker so that a missing file is part of the
// fingerprint too.
uint64_t fnv1a_file(const std::filesystem::path& file, uint64_t h = 14695981039346656037ull);
std::string hex16(uint64_t v);

// Fields escape backslash, tab, newline and carriage return as \\ \t \n \r.
std::string escape_field(std::string_view s);
std::string unescape_field(std::string_view s);
std::vector<std::string> split_fields(const std::string& line);  // on tabs, unescaped
std::string join_fields(const std::vector<std::string>& fields);  // escaped, tab-joined

// %.17g: doubles survive the text round trip exactly.
std::string exact(double v);
double parse_double(const std::string& s, const std::string& what);
long long parse_integer(const std::string& s, const std::string& what);

struct JobFile {
  std::string kind;                 // "cfn-eval-cells", "cfn-learn-sweep"
  std::string grid;                 // fingerprint, 16 hex digits
  std::size_t jobs = 0;             // jobs in the whole grid
  std::optional<Shard> shard;       // set in shard files
  std::vector<std::string> meta;    // header lines after "# ", the grid's own
  std::string columns;              // the column-name line
  std::map<std::size_t, std::string> rows;  // job index -> its whole line (index included)
};

// A job file's header with no rows yet: what every grid's job_file() starts from.
JobFile job_file_header(const std::string& kind, const std::string& grid, std::size_t jobs,
                        const std::optional<Shard>& shard, std::string columns);

std::string format_job_file(const JobFile& f);
// Writes to <file>.partial, then renames: a file under its name is whole.
void write_job_file(const JobFile& f, const std::filesystem::path& file);
// Reads and checks one file (kind, header, rows in range, no index twice, the end line and its
// count). Throws JobFileError "<file>: <what>".
JobFile read_job_file(const std::filesystem::path& file, const std::string& kind);

// Shard files in a folder: <stem>-<K>-of-<N>.tsv.
std::filesystem::path shard_file_name(const std::filesystem::path& dir, const std::string& stem, Shard s);

// Whether `file` is this grid's whole shard file already (for --resume): it reads without error,
// of this kind, grid and shard. A file of another grid or an unfinished one is not.
bool shard_done(const std::filesystem::path& file, const std::string& kind, const std::string& grid, Shard s);

struct ShardScan {
  std::vector<std::filesystem::path> files;   // every shard file found, sorted
  std::vector<JobFile> complete;              // read without error
  std::vector<std::string> broken;            // "<file>: <what>" for the others (unfinished, ...)
  std::vector<std::size_t> missing_jobs;      // jobs of the grid in no complete file
  std::vector<Shard> missing_shards;          // shards (of the files' N) that hold missing jobs
  std::vector<std::string> duplicates;        // "job J in A and B"
};
// Reads every <stem>-K-of-N.tsv in dir. Throws JobFileError when there are none, or when the
// complete files disagree on the grid (fingerprint, size, meta, columns).
ShardScan scan_shards(const std::filesystem::path& dir, const std::string& stem, const std::string& kind);

// The merged file (no shard line, every row), or JobFileError listing everything that is wrong:
// unfinished or unreadable shard files, missing jobs and the shards to re-run, duplicated jobs.
JobFile merge_shards(const ShardScan& scan);

// "2,5,7": a Slurm --array list of shard indices.
std::string array_list(const std::vector<Shard>& shards);

}  // namespace cfn::eval
