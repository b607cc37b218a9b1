// The race physics as a `cfn` option, the same for every subcommand that flies (race, eval,
// dataset, learn), so that an experiment records, learns and flies one physics.
#pragma once

#include "host_sim/eval/race.hpp"

#include <CLI/CLI.hpp>

#include <stdexcept>
#include <string>

namespace cfn::cli {

// Parsed when the command line is: an unknown name is an error that names the two accepted.
inline void add_physics_option(CLI::App& app, eval::PhysicsStep& physics) {
  app.add_option_function<std::string>(
         "--physics",
         [&physics](const std::string& text) {
           try {
             physics = eval::parse_physics_step(text);
           } catch (const std::invalid_argument& e) {
             throw CLI::ValidationError(e.what());
           }
         },
         "the physics step: rk3-2ms (one RungeKutta3 step per firmware step, the default: every current result "
         "was flown with it) or rk2-1ms (two RungeKutta2 steps, the default until 2026-12-25; docs/physics.md)")
      ->default_str(eval::physics_step_name(physics));
}

}  // namespace cfn::cli
