// The `cfn` front end's subcommands register themselves here, one file per area
// (tools/cfn/<area>_commands.cpp), so that areas do not edit a shared main().
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <vector>

namespace cfn::cli {

using RegisterFn = void (*)(CLI::App& app);

// All registered areas, in registration order (static-initialisation order across files is
// unspecified, so main() sorts subcommands by name for help output).
inline std::vector<RegisterFn>& registry() {
  static std::vector<RegisterFn> fns;
  return fns;
}

// `static const cfn::cli::Registrar reg{&register_track_commands};` in an area's file.
struct Registrar {
  explicit Registrar(RegisterFn fn) { registry().push_back(fn); }
};

}  // namespace cfn::cli
