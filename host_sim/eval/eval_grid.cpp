#include "host_sim/eval/eval_grid.hpp"

#include "host_sim/world/centerline.hpp"
#include "host_sim/world/track.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

namespace cfn::eval {

namespace fs = std::filesystem;

namespace {

const char* status_text(CellRecord::Status s) {
  switch (s) {
    case CellRecord::Status::Flown: return "flown";
    case CellRecord::Status::Failed: return "failed";
    case CellRecord::Status::NotLoaded: return "not-loaded";
  }
  return "?";
}

std::string relative_to(const fs::path& p, const fs::path& dir) {
  if (p.empty()) return {};
  const fs::path r = p.lexically_relative(dir);
  return (r.empty() ? p : r).generic_string();
}

}  // namespace

EvalGrid::EvalGrid(EvalGridOptions o) : options_(std::move(o)) {
  if (options_.track_files.empty()) throw std::runtime_error("the grid has no track");
  if (options_.policies.empty()) throw std::runtime_error("the grid has no policy");
  if (options_.conditions.empty()) throw std::runtime_error("the grid has no condition");
  if (options_.seeds.empty()) throw std::runtime_error("the grid has no seed");
  for (const auto& text : options_.policies) {
    specs_.push_back(parse_policy(text, options_.cfn_calib, options_.end2end_calib));
  }
  for (const auto& f : options_.track_files) {
    const auto track = world::load_track(f);
    const world::Centerline c(track.points());
    references_.push_back(reference_race(track, c, options_.limits));
    track_names_.push_back(track.name);
    scale_ = std::max(scale_, references_.back().max_speed_m_s);
  }
  scale_ = 5.0 * std::ceil(scale_ / 5.0);  // one colour scale: the fastest reference, up to 5 m/s

  std::size_t row = 0;
  for (const auto& condition : options_.conditions) {
    for (const uint64_t seed : options_.seeds) {
      for (std::size_t p = 0; p < specs_.size(); ++p, ++row) {
        for (std::size_t t = 0; t < track_names_.size(); ++t) {
          cells_.push_back(EvalCell{cells_.size(), row, t, condition, seed, p});
        }
      }
    }
  }

  // The fingerprint: every option that changes a cell, and the bytes of every input file.
  std::ostringstream d;
  d << "perception " << options_.perception << "\ncamera_input " << options_.camera_input << "\n";
  uint64_t h = fnv1a(d.str());
  if (options_.perception) h = fnv1a_file(options_.perception_model, fnv1a("perception_model " + options_.perception_model.string(), h));
  if (options_.perception && options_.waypoint_filter_milli != 0)  // off leaves older grids' fingerprints as they were
    h = fnv1a("waypoint_filter " + std::to_string(options_.waypoint_filter_milli) + "\n", h);
  // The diagnostics, only when on: off leaves older grids' fingerprints as they were.
  std::ostringstream diag;
  diag.precision(17);
  if (const WaypointNoiseOptions& w = options_.waypoint_noise; w.on())
    diag << "waypoint_noise " << w.sigma_m << " " << w.correlation_s << " " << w.gain.transpose() << " "
         << w.offset_m.transpose() << " " << w.bearing_gain << "\n";
  if (const TruthFrames& t = options_.truth_frames; t.on())
    diag << "truth_frames " << static_cast<int>(t.when) << " " << t.share << " " << t.waypoint
         << (t.when == TruthFrames::When::AfterReset ? " " + std::to_string(t.seconds) : std::string()) << "\n";
  if (options_.camera_uptilt_deg != render::kShippedCameraUptiltDeg) diag << "camera_uptilt " << options_.camera_uptilt_deg << "\n";
  if (options_.camera_supersample != render::kShippedSupersample)
    diag << "camera_supersample " << options_.camera_supersample << "\n";
  // Keyed to rk2-1ms, the default when grids first had fingerprints, not to kDefaultPhysics: a
  // grid keeps its fingerprint when the default changes, so --resume never mixes two physics.
  if (options_.physics != PhysicsStep::Rk2Every1ms) diag << "physics " << physics_step_name(options_.physics) << "\n";
  if (!options_.host_perception_model.empty())
    diag << "host_perception " << options_.host_perception_arch << " " << options_.host_perception_model.string() << "\n";
  if (!diag.str().empty()) h = fnv1a(diag.str(), h);
  if (!options_.host_perception_model.empty()) h = fnv1a_file(options_.host_perception_model, h);
  for (const auto& c : options_.conditions) h = fnv1a("condition " + c + "\n", h);
  for (const uint64_t s : options_.seeds) h = fnv1a("seed " + std::to_string(s) + "\n", h);
  for (std::size_t t = 0; t < track_names_.size(); ++t) {
    h = fnv1a_file(options_.track_files[t], fnv1a("track " + track_names_[t] + "\n", h));
  }
  for (const auto& s : specs_) {
    h = fnv1a("policy " + s.name + " " + std::to_string(static_cast<int>(s.kind)) + "\n", h);
    if (!s.model.empty()) h = fnv1a_file(s.model, h);
    if (!s.calib.empty()) h = fnv1a_file(s.calib, h);
  }
  fingerprint_ = hex16(h);
}

std::string EvalGrid::row_label(std::size_t row) const {
  const std::size_t per_condition = options_.seeds.size() * specs_.size();
  const std::string& condition = options_.conditions[row / per_condition];
  const uint64_t seed = options_.seeds[(row % per_condition) / specs_.size()];
  std::string label = specs_[row % specs_.size()].name;
  if (options_.conditions.size() > 1) label += " · " + condition;
  if (options_.seeds.size() > 1) label += " · seed " + std::to_string(seed);
  return label;
}

std::string EvalGrid::run_name(const EvalCell& c) const {
  std::string name = track_names_[c.track] + "-" + specs_[c.policy].name;
  if (options_.conditions.size() > 1) name += "-" + c.condition;
  if (options_.seeds.size() > 1) name += "-seed" + std::to_string(c.seed);
  return name;
}

std::string EvalGrid::plan(const std::optional<Shard>& shard) const {
  std::size_t n = 0;
  for (const auto& c : cells_) n += !shard || shard->owns(c.index);
  std::ostringstream o;
  o << "# cfn eval plan: grid " << fingerprint_ << ", " << cells_.size() << " jobs";
  if (shard) o << "; shard " << shard->text() << " holds " << n << " of them";
  o << "\njob\trow\tcondition\tseed\tpolicy\ttrack\n";
  for (const auto& c : cells_) {
    if (shard && !shard->owns(c.index)) continue;
    o << join_fields({std::to_string(c.index), row_label(c.row), c.condition, std::to_string(c.seed),
                      options_.policies[c.policy], options_.track_files[c.track].string()})
      << "\n";
  }
  return o.str();
}

JobFile EvalGrid::job_file(const std::optional<Shard>& shard) const {
  JobFile f = job_file_header(kEvalCellsKind, fingerprint_, cells_.size(), shard, kCellColumns);
  f.meta.push_back("scale " + exact(scale_));
  for (std::size_t t = 0; t < track_names_.size(); ++t) {
    f.meta.push_back("track " + join_fields({track_names_[t], exact(references_[t].time_s),
                                             exact(references_[t].max_speed_m_s)}));
  }
  const std::size_t rows = cells_.empty() ? 0 : cells_.back().row + 1;
  for (std::size_t r = 0; r < rows; ++r) f.meta.push_back("row " + escape_field(row_label(r)));
  return f;
}

std::string format_cell(const CellRecord& r, const fs::path& out_dir) {
  std::vector<std::string> f{std::to_string(r.index), r.row_label, r.track, std::to_string(r.seed),
                             status_text(r.status), r.why_not};
  if (r.status == CellRecord::Status::Flown) {
    const RaceResult& x = r.result;
    for (const std::string& v :
         {std::to_string(x.gates_passed), std::to_string(x.gates_total), std::to_string(x.resets),
          std::to_string(x.crashes), exact(x.time_s), exact(x.mean_speed_m_s), exact(x.max_speed_m_s),
          exact(x.on_track_fraction), relative_to(x.flight_log, out_dir), relative_to(x.plot, out_dir)}) {
      f.push_back(v);
    }
  } else {
    f.resize(16);
  }
  return join_fields(f);
}

CellRecord parse_cell(const std::string& line, const fs::path& out_dir) {
  const auto f = split_fields(line);
  if (f.size() != 16) {
    throw JobFileError("a cell row has " + std::to_string(f.size()) + " fields, expected 16: " + line.substr(0, 80));
  }
  CellRecord r;
  const std::string what = "cell " + f[0];
  r.index = static_cast<std::size_t>(parse_integer(f[0], what + " job"));
  r.row_label = f[1];
  r.track = f[2];
  r.seed = static_cast<uint64_t>(parse_integer(f[3], what + " seed"));
  if (f[4] == "flown") {
    r.status = CellRecord::Status::Flown;
  } else if (f[4] == "failed") {
    r.status = CellRecord::Status::Failed;
  } else if (f[4] == "not-loaded") {
    r.status = CellRecord::Status::NotLoaded;
  } else {
    throw JobFileError(what + ": unknown status '" + f[4] + "'");
  }
  r.why_not = f[5];
  if (r.status == CellRecord::Status::Flown) {
    RaceResult& x = r.result;
    x.track = r.track;
    x.pilot = r.row_label;
    x.gates_passed = static_cast<int>(parse_integer(f[6], what + " gates_passed"));
    x.gates_total = static_cast<int>(parse_integer(f[7], what + " gates_total"));
    x.resets = static_cast<int>(parse_integer(f[8], what + " resets"));
    x.crashes = static_cast<int>(parse_integer(f[9], what + " crashes"));
    x.time_s = parse_double(f[10], what + " time_s");
    x.mean_speed_m_s = parse_double(f[11], what + " mean_speed_m_s");
    x.max_speed_m_s = parse_double(f[12], what + " max_speed_m_s");
    x.on_track_fraction = parse_double(f[13], what + " on_track_fraction");
    if (!f[14].empty()) x.flight_log = out_dir / f[14];
    if (!f[15].empty()) x.plot = out_dir / f[15];
  }
  return r;
}

struct CellRunner::Loaded {
  std::map<std::size_t, std::shared_ptr<const Policy>> policies;
  std::map<std::size_t, std::string> errors;  // policies that did not load
};

CellRunner::CellRunner(const EvalGrid& grid, fs::path out_dir, const node::Networks& networks)
    : grid_(grid), out_dir_(std::move(out_dir)), networks_(networks), loaded_(std::make_unique<Loaded>()) {}

CellRunner::~CellRunner() = default;

CellRecord CellRunner::run(const EvalCell& cell) {
  CellRecord r;
  r.index = cell.index;
  r.row_label = grid_.row_label(cell.row);
  r.track = grid_.track_names()[cell.track];
  r.seed = cell.seed;
  const PolicySpec& spec = grid_.policy(cell.policy);
  if (!loaded_->policies.count(cell.policy) && !loaded_->errors.count(cell.policy)) {
    try {
      loaded_->policies[cell.policy] = Policy::load(spec);
    } catch (const PolicyError& e) {
      loaded_->errors[cell.policy] = e.what();
      std::fprintf(stderr, "cfn eval: %s\n", e.what());
    }
  }
  if (auto e = loaded_->errors.find(cell.policy); e != loaded_->errors.end()) {
    r.status = CellRecord::Status::NotLoaded;
    r.why_not = e->second;
    return r;
  }
  const auto& policy = loaded_->policies.at(cell.policy);
  const EvalGridOptions& g = grid_.options();
  RaceOptions o;
  o.track_file = g.track_files[cell.track];
  o.pilot = policy->pilot();
  o.camera = policy->needs_camera() || g.perception;
  o.perception = g.perception;
  o.condition = cell.condition;
  o.camera_input = render::parse_network_input(g.camera_input);
  o.camera_uptilt_deg = g.camera_uptilt_deg;
  o.camera_supersample = g.camera_supersample;
  o.physics = g.physics;
  o.out_dir = out_dir_;
  o.run_name = grid_.run_name(cell);
  o.seed = cell.seed;
  o.waypoint_noise = g.waypoint_noise;
  o.truth_frames = g.truth_frames;
  o.host_perception_model = g.host_perception_model;
  o.host_perception_arch = g.host_perception_arch;
  o.plot_speed_scale_m_s = grid_.plot_speed_scale_m_s();
  try {
    auto link = policy->firmware(networks_);
    r.result = run_race(o, *link);
    r.result.pilot = r.row_label;
    r.status = CellRecord::Status::Flown;
  } catch (const std::exception& ex) {
    r.status = CellRecord::Status::Failed;
    r.why_not = ex.what();
    std::fprintf(stderr, "cfn eval: %s on %s: %s\n", r.row_label.c_str(), r.track.c_str(), ex.what());
  }
  return r;
}

double plot_scale_of(const JobFile& cells) {
  for (const auto& m : cells.meta) {
    if (m.rfind("scale ", 0) == 0) return parse_double(m.substr(6), "the cells' colour scale");
  }
  throw JobFileError("the cells file has no 'scale' header line");
}

EvalTable eval_table_of(const JobFile& cells, const fs::path& out_dir) {
  EvalTable t;
  for (const auto& m : cells.meta) {
    if (m.rfind("track ", 0) == 0) {
      const auto f = split_fields(m.substr(6));
      if (f.size() != 3) throw JobFileError("a 'track' header line needs a name, a reference time and speed");
      t.tracks.push_back(f[0]);
      t.reference_time_s.push_back(parse_double(f[1], "track " + f[0] + " reference time"));
      t.reference_max_speed.push_back(parse_double(f[2], "track " + f[0] + " reference speed"));
    } else if (m.rfind("row ", 0) == 0) {
      EvalRow row;
      row.policy = unescape_field(m.substr(4));
      t.rows.push_back(row);
    }
  }
  if (t.tracks.empty()) throw JobFileError("the cells file names no track");
  if (cells.rows.size() != cells.jobs || cells.jobs != t.tracks.size() * t.rows.size()) {
    throw JobFileError("the cells file holds " + std::to_string(cells.rows.size()) + " of " +
                       std::to_string(cells.jobs) + " jobs for " + std::to_string(t.rows.size()) + " rows × " +
                       std::to_string(t.tracks.size()) + " tracks: not a whole grid");
  }
  for (const auto& [job, line] : cells.rows) {
    const CellRecord r = parse_cell(line, out_dir);
    EvalRow& row = t.rows[job / t.tracks.size()];
    if (r.row_label != row.policy || r.track != t.tracks[job % t.tracks.size()]) {
      throw JobFileError("cell " + std::to_string(job) + " is '" + r.row_label + "' on " + r.track +
                         ", where the grid has '" + row.policy + "' on " + t.tracks[job % t.tracks.size()]);
    }
    if (r.status == CellRecord::Status::NotLoaded) {
      row.why_not = r.why_not;  // the policy did not load: the row says why, no cell was flown
      continue;
    }
    EvalEntry e;
    e.flown = r.status == CellRecord::Status::Flown;
    e.why_not = r.why_not;
    e.result = r.result;
    row.tracks.push_back(e);
  }
  return t;
}

}  // namespace cfn::eval
