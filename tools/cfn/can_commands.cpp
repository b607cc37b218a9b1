// `cfn can ...`: decode a candump log, record a bus, print the bus-load budget.
// The work is in transport/can_tools.hpp; this file only wires options to it.
#include "tools/cfn/registry.hpp"

#include "transport/can_tools.hpp"

#include <fstream>
#include <iostream>
#include <memory>
#include <string>

namespace {

struct CanOptions {
  std::string decode_file;
  std::string bus_spec = "udp://239.74.163.2:43113";
  std::string out_file;
  std::uint64_t duration_frames = 0;
  int idle_timeout_ms = 2000;
  std::string interface_name = "can0";
};

void register_can_commands(CLI::App& app) {
  auto opts = std::make_shared<CanOptions>();
  CLI::App* can = app.add_subcommand("can", "CAN bus tools: decode, record, load");
  can->require_subcommand(1);

  CLI::App* load = can->add_subcommand("load", "Print the CAN FD bus-load budget of the SIL traffic");
  load->callback([] { cfn::transport::print_bus_load(std::cout); });

  CLI::App* decode = can->add_subcommand("decode", "Print each transfer of a candump log as a named message");
  decode->add_option("file", opts->decode_file, "candump log ('-' for stdin)")->required();
  decode->callback([opts] {
    if (opts->decode_file == "-") {
      cfn::transport::decode_log(std::cin, "<stdin>", std::cout);
      return;
    }
    std::ifstream in(opts->decode_file);
    if (!in) throw cfn::transport::TransportError(opts->decode_file + ": cannot open for reading");
    cfn::transport::decode_log(in, opts->decode_file, std::cout);
  });

  CLI::App* rec = can->add_subcommand("record", "Record a bus to a candump log stamped with simulated time");
  rec->add_option("--can", opts->bus_spec, "bus spec: udp://GROUP:PORT, socketcan:IFACE, mem:NAME")
      ->capture_default_str();
  rec->add_option("--out", opts->out_file, "candump log to write")->required();
  rec->add_option("--duration-frames", opts->duration_frames, "stop after this many frames (0: until idle)")
      ->capture_default_str();
  rec->add_option("--idle-timeout-ms", opts->idle_timeout_ms, "stop when no frame arrives for this long")
      ->capture_default_str()->check(CLI::Range(1, 3'600'000));
  rec->add_option("--interface", opts->interface_name, "interface name written in the log")
      ->capture_default_str();
  rec->callback([opts] {
    std::unique_ptr<cfn::transport::Bus> bus = cfn::transport::open_bus(opts->bus_spec);
    std::ofstream out(opts->out_file);
    if (!out) throw cfn::transport::TransportError(opts->out_file + ": cannot open for writing");
    const auto summary = cfn::transport::record(*bus, out, opts->duration_frames,
                                                std::chrono::milliseconds(opts->idle_timeout_ms),
                                                opts->interface_name);
    std::cerr << "recorded " << summary.frames << " frames from " << bus->spec() << " to "
              << opts->out_file << " (last simulated time " << summary.last_time_us << " us)\n";
  });
}

const cfn::cli::Registrar kCanCommands{&register_can_commands};

}  // namespace
