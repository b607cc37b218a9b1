// bench_udp_roundtrip: what one lockstep round trip costs on the udp bus by itself, without the
// simulator or the firmware: two processes on one bus spec, one sends a batch of N frames and
// waits for M back, the other answers each batch of N with a batch of M. Prints the wall
// microseconds per round trip. The bus's wire format is the spec's (`?format=cannelloni` packs
// a batch into as few datagrams as hold it; python-can's format sends one datagram per frame):
//
//   tests/transport/netns_run.sh build/host/tools/bench_udp_roundtrip --out 9 --back 4
//   tests/transport/netns_run.sh build/host/tools/bench_udp_roundtrip --out 9 --back 4 --can 'udp://239.74.163.2:43113?format=cannelloni'
//
// Network safety: refuses to run where any interface but loopback exists (run it through
// tests/transport/netns_run.sh).
#include "transport/bus.hpp"
#include "transport/udp_multicast.hpp"

#include <CLI/CLI.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using namespace std::chrono_literals;
using cfn::transport::CanFrame;

std::vector<CanFrame> batch(std::uint32_t base, int count, int len) {
  std::vector<CanFrame> frames(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    CanFrame& f = frames[static_cast<std::size_t>(i)];
    f.id = base + static_cast<std::uint32_t>(i);
    f.len = static_cast<std::uint8_t>(len);
    for (int j = 0; j < len; ++j) f.data[static_cast<std::size_t>(j)] = static_cast<std::uint8_t>(i + j);
  }
  return frames;
}

// Reads frames until `count` with ids from `base` have arrived; false after a second without one.
bool await(cfn::transport::Bus& bus, std::uint32_t base, int count) {
  int got = 0;
  while (got < count) {
    const auto f = bus.receive(1'000'000us);
    if (!f) return false;
    if (f->id >= base && f->id < base + static_cast<std::uint32_t>(count)) ++got;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_udp_roundtrip: wall time of one batch-and-answer round trip on the udp bus"};
  std::string spec = "udp://239.74.163.2:43113";
  int out = 9, back = 4, len = 24, trips = 20000;
  app.add_option("--can", spec, "bus spec")->capture_default_str();
  app.add_option("--out", out, "frames per batch sent (a SIL step sends about 9)")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_option("--back", back, "frames per answer")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_option("--len", len, "data bytes per frame (a CAN FD length)")->check(CLI::IsMember({0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64}))->capture_default_str();
  app.add_option("--trips", trips, "round trips timed")->check(CLI::Range(1, 10'000'000))->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    if (spec.rfind("udp", 0) != 0) throw std::runtime_error("--can: this benchmark is for the udp bus");
    if (!cfn::transport::only_loopback_interfaces())
      throw std::runtime_error("refusing the udp bus outside a private network namespace; run via "
                               "tests/transport/netns_run.sh");
    constexpr std::uint32_t kOutBase = 0x10000000, kBackBase = 0x11000000;
    const std::vector<CanFrame> request = batch(kOutBase, out, len), answer = batch(kBackBase, back, len);
    auto bus = cfn::transport::open_bus(spec);  // before the fork: the answerer's socket is its own
    const pid_t child = ::fork();
    if (child < 0) throw std::runtime_error("fork() failed");
    if (child == 0) {
      auto peer = cfn::transport::open_bus(spec);
      peer->send_batch(answer.data(), answer.size());  // "ready"
      for (int i = 0; i <= trips; ++i) {  // one warm-up trip
        if (!await(*peer, kOutBase, out)) ::_exit(2);
        peer->send_batch(answer.data(), answer.size());
      }
      ::_exit(0);
    }
    if (!await(*bus, kBackBase, back)) throw std::runtime_error("the answering process did not start");
    bus->send_batch(request.data(), request.size());  // the warm-up trip
    if (!await(*bus, kBackBase, back)) throw std::runtime_error("no answer to the warm-up trip");
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < trips; ++i) {
      bus->send_batch(request.data(), request.size());
      if (!await(*bus, kBackBase, back)) throw std::runtime_error("no answer to trip " + std::to_string(i));
    }
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    int status = 0;
    ::waitpid(child, &status, 0);
    std::printf("%s: %d frames out, %d back, %d bytes each: %.1f us per round trip (%d trips)\n",
                bus->spec().c_str(), out, back, len, us / trips, trips);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_udp_roundtrip: %s\n", e.what());
    return 1;
  }
}
