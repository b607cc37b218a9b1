// `cfn`: one front end with subcommands (race, train, eval, export, can ..., track ..., bench),
// in the style of git or west. Each area registers its subcommands through registry.hpp.
#include "tools/cfn/registry.hpp"

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  CLI::App app{"cfn: vision-based UAV racing stack (firmware core, simulator, training, CAN tools)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "cfn 0.1.0");
  for (auto fn : cfn::cli::registry()) fn(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "cfn: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
