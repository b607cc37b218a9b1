// `cfn track check FILE...` and `cfn track list [DIR]`: validate and summarise race tracks.
#include "tools/cfn/registry.hpp"

#include "host_sim/world/centerline.hpp"
#include "host_sim/world/gate.hpp"
#include "host_sim/world/track.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace {

struct Summary {
  cfn::world::Track track;
  double length_m = 0.0;
  double min_radius_m = 0.0;
  Eigen::Vector3d lo, hi;  // bounds of the sampled centerline
};

Summary summarise(const std::string& file) {
  Summary s{cfn::world::load_track(file), 0.0, 0.0, {}, {}};
  const cfn::world::Centerline line(s.track.points());
  (void)cfn::world::make_gates(s.track, line);  // gates must have a defined frame too
  s.length_m = line.length();
  s.min_radius_m = line.min_turn_radius_m();
  s.lo = s.hi = line.position(0.0);
  for (double d = 0.0; d < line.length(); d += 0.25) {
    const Eigen::Vector3d p = line.position(d);
    s.lo = s.lo.cwiseMin(p);
    s.hi = s.hi.cwiseMax(p);
  }
  return s;
}

void register_track_commands(CLI::App& app) {
  auto* track = app.add_subcommand("track", "Race track files (cfn-track-1)");
  track->require_subcommand(1);

  auto files = std::make_shared<std::vector<std::string>>();
  auto* check = track->add_subcommand("check", "Load tracks strictly and print a summary");
  check->add_option("FILE", *files, "Track files")->required();
  check->callback([files] {
    for (const auto& f : *files) {
      const Summary s = summarise(f);  // throws TrackError: main() prints it and exits 1
      std::printf(
          "%s: name %s, laps %d, gates %d, points %zu, length %.1f m, min turn radius %.1f m, "
          "corridor %.1f m, bounds x [%.1f, %.1f] y [%.1f, %.1f] z [%.1f, %.1f] m\n",
          f.c_str(), s.track.name.c_str(), s.track.laps, s.track.gate_count(),
          s.track.path.size(), s.length_m, s.min_radius_m, s.track.corridor_half_width_m,
          s.lo.x(), s.hi.x(), s.lo.y(), s.hi.y(), s.lo.z(), s.hi.z());
    }
  });

  auto dir = std::make_shared<std::string>("host_sim/tracks");
  auto* list = track->add_subcommand("list", "List the tracks under DIR (and its train/, test/)");
  list->add_option("DIR", *dir, "Directory (default host_sim/tracks)");
  list->callback([dir] {
    std::vector<std::filesystem::path> found;
    for (const auto& sub : {std::filesystem::path(*dir), std::filesystem::path(*dir) / "train",
                            std::filesystem::path(*dir) / "test"})
      if (std::filesystem::is_directory(sub))
        for (const auto& f : cfn::world::list_track_files(sub)) found.push_back(f);
    if (found.empty()) throw cfn::world::TrackError(*dir + ": no track files (*.json) found");
    for (const auto& f : found) {
      const Summary s = summarise(f.string());
      std::printf("%-32s %2d gates  %6.1f m  min radius %5.1f m  %s\n", s.track.name.c_str(),
                  s.track.gate_count(), s.length_m, s.min_radius_m, f.string().c_str());
    }
  });
}

const cfn::cli::Registrar registrar{&register_track_commands};

}  // namespace
