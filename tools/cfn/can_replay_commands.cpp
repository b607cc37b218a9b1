// `cfn can replay FILE`: feed the host frames of a recorded SIL bus into a fresh firmware node
// and compare what it sends with the recorded firmware frames (firmware/platform/posix/replay).
#include "tools/cfn/registry.hpp"

#include "firmware/platform/posix/replay.hpp"
#include "transport/bus.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

namespace {

struct ReplayArgs {
  std::string file;
  int node_id = 10;
};

void register_can_replay(CLI::App& app) {
  // `cfn can` is registered by can_commands.cpp; registration order across files is unspecified,
  // so add the parent here if it is not there yet.
  CLI::App* can = nullptr;
  try {
    can = app.get_subcommand("can");
  } catch (const CLI::OptionNotFound&) {
    can = app.add_subcommand("can", "CAN bus tools: decode, record, load, replay");
    can->require_subcommand(1);
  }
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* rep = can->add_subcommand(
      "replay", "Replay a recorded SIL bus into a fresh firmware node and compare its frames");
  rep->add_option("file", args->file, "candump log of a SIL run (<run>.candump.log)")->required();
  rep->add_option("--node-id", args->node_id, "node-ID of the firmware in the recording")
      ->capture_default_str()->check(CLI::Range(1, 127));
  rep->callback([args] {
    std::ifstream in(args->file);
    if (!in) throw cfn::transport::TransportError(args->file + ": cannot open for reading");
    const auto report = cfn::sil::replay(in, args->file, static_cast<std::uint8_t>(args->node_id));
    std::printf("%s\n", cfn::sil::describe(report, args->file).c_str());
    std::fflush(stdout);
    if (!report.identical()) std::exit(1);
  });
}

const cfn::cli::Registrar kCanReplay{&register_can_replay};

}  // namespace
