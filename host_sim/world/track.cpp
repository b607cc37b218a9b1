#include "host_sim/world/track.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace cfn::world {
namespace {

using nlohmann::json;

// Every error goes through here so that the message always reads "<source>: <field>: <what>".
[[noreturn]] void fail(const std::string& source, const std::string& field, const std::string& what) {
  throw TrackError(source + ": " + field + ": " + what);
}

std::string number_text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

const char* type_name(const json& j) { return j.type_name(); }

void require_keys(const std::string& src, const std::string& field, const json& obj,
                  const std::set<std::string>& required, const std::set<std::string>& optional) {
  if (!obj.is_object()) fail(src, field.empty() ? "(top level)" : field,
                             std::string("must be an object, got ") + type_name(obj));
  const std::string prefix = field.empty() ? "" : field + ".";
  for (const auto& key : required)
    if (!obj.contains(key)) fail(src, prefix + key, "missing");
  for (const auto& [key, value] : obj.items()) {
    (void)value;
    if (!required.count(key) && !optional.count(key)) fail(src, prefix + key, "unknown key");
  }
}

// JSON cannot carry NaN or infinity: a NaN literal is a syntax error, a number that overflows a
// double is rejected by the parser, and a NaN written by a tool arrives as null (not a number).
double finite_number(const std::string& src, const std::string& field, const json& j) {
  if (!j.is_number()) fail(src, field, std::string("must be a number, got ") + type_name(j));
  return j.get<double>();
}

double positive_number(const std::string& src, const std::string& field, const json& j) {
  const double v = finite_number(src, field, j);
  if (!(v > 0.0)) fail(src, field, "must be > 0, got " + number_text(v));
  return v;
}

bool valid_name(const std::string& name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           c == '-' || c == '_';
  });
}

}  // namespace

std::vector<Eigen::Vector3d> Track::points() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(path.size());
  for (const auto& p : path) out.push_back(p.pos);
  return out;
}

int Track::gate_count() const {
  return static_cast<int>(std::count_if(path.begin(), path.end(),
                                        [](const PathPoint& p) { return p.gate.has_value(); }));
}

Track parse_track(std::string_view json_text, const std::string& src) {
  json doc;
  try {
    doc = json::parse(json_text.begin(), json_text.end());
  } catch (const json::exception& e) {  // syntax errors, and numbers that overflow a double
    fail(src, "(syntax)", std::string("invalid JSON: ") + e.what());
  }
  require_keys(src, "", doc, {"format", "name", "path", "corridor_half_width_m"}, {"laps"});

  const json& format = doc["format"];
  if (!format.is_string() || format.get<std::string>() != kTrackFormat)
    fail(src, "format", std::string("must be \"") + kTrackFormat + "\", got " + format.dump());

  Track track;
  const json& name = doc["name"];
  if (!name.is_string()) fail(src, "name", std::string("must be a string, got ") + type_name(name));
  track.name = name.get<std::string>();
  if (!valid_name(track.name))
    fail(src, "name", "must be non-empty letters, digits, '-' or '_', got " + name.dump());

  if (doc.contains("laps")) {
    const json& laps = doc["laps"];
    if (!laps.is_number_integer())
      fail(src, "laps", std::string("must be an integer, got ") + laps.dump());
    const auto v = laps.get<long long>();
    if (v < 1 || v > 100) fail(src, "laps", "must be in [1, 100], got " + std::to_string(v));
    track.laps = static_cast<int>(v);
  }
  track.corridor_half_width_m =
      positive_number(src, "corridor_half_width_m", doc["corridor_half_width_m"]);

  const json& path = doc["path"];
  if (!path.is_array()) fail(src, "path", std::string("must be an array, got ") + type_name(path));
  if (path.size() < kMinPathPoints)
    fail(src, "path", "must have at least " + std::to_string(kMinPathPoints) + " points, got " +
                          std::to_string(path.size()));
  for (std::size_t i = 0; i < path.size(); ++i) {
    const std::string field = "path[" + std::to_string(i) + "]";
    require_keys(src, field, path[i], {"pos"}, {"gate"});
    PathPoint point;
    const json& pos = path[i]["pos"];
    if (!pos.is_array() || pos.size() != 3)
      fail(src, field + ".pos", "must be an array of 3 numbers [x, y, z], got " + pos.dump());
    for (int k = 0; k < 3; ++k)
      point.pos[k] = finite_number(src, field + ".pos[" + std::to_string(k) + "]", pos[k]);
    if (!(point.pos.z() > 0.0))
      fail(src, field + ".pos[2]", "height must be > 0, got " + number_text(point.pos.z()));
    if (path[i].contains("gate")) {
      if (i == 0) fail(src, field + ".gate", "the first point is the start and carries no gate");
      const json& gate = path[i]["gate"];
      require_keys(src, field + ".gate", gate, {"width_m", "height_m"}, {});
      point.gate = GateOpening{positive_number(src, field + ".gate.width_m", gate["width_m"]),
                               positive_number(src, field + ".gate.height_m", gate["height_m"])};
    }
    track.path.push_back(point);
  }
  for (std::size_t i = 0; i < track.path.size(); ++i) {
    const std::size_t prev = (i + track.path.size() - 1) % track.path.size();
    const double d = (track.path[i].pos - track.path[prev].pos).norm();
    if (d < kMinPointSpacing_m)
      fail(src, "path[" + std::to_string(i) + "].pos",
           "closer than " + number_text(kMinPointSpacing_m) + " m to path[" +
               std::to_string(prev) + "] (" + number_text(d) + " m)");
  }
  if (track.gate_count() == 0) fail(src, "path", "has no gate");
  return track;
}

Track load_track(const std::filesystem::path& file) {
  const std::string src = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw TrackError(src + ": cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  Track track = parse_track(text.str(), src);
  if (track.name != file.stem().string())
    fail(src, "name", "must equal the file name stem \"" + file.stem().string() + "\", got \"" +
                          track.name + "\"");
  return track;
}

std::vector<std::filesystem::path> list_track_files(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir))
    throw TrackError(dir.string() + ": not a directory");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.is_regular_file() && entry.path().extension() == ".json") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::filesystem::path> resolve_track_files(const std::filesystem::path& file_or_dir) {
  const std::string list = file_or_dir.string();
  if (list.find(',') != std::string::npos) {
    std::vector<std::filesystem::path> all;
    std::size_t begin = 0;
    while (begin <= list.size()) {
      const std::size_t end = std::min(list.find(',', begin), list.size());
      if (end == begin) throw TrackError("'" + list + "': an empty entry in the track list");
      for (auto& f : resolve_track_files(list.substr(begin, end - begin))) {
        for (const auto& seen : all)
          if (std::filesystem::equivalent(seen, f))
            throw TrackError(f.string() + ": named twice in the track list '" + list + "'");
        all.push_back(std::move(f));
      }
      begin = end + 1;
    }
    return all;
  }
  if (std::filesystem::is_directory(file_or_dir)) {
    auto files = list_track_files(file_or_dir);
    if (files.empty()) throw TrackError(file_or_dir.string() + ": no .json track files in this folder");
    return files;
  }
  if (!std::filesystem::exists(file_or_dir))
    throw TrackError(file_or_dir.string() + ": no such track file or folder");
  return {file_or_dir};
}

}  // namespace cfn::world
