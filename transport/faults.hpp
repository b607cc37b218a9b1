// Deterministic bus faults, drawn from a seeded generator per sending endpoint, shared by the
// mem bus and by FaultyBus (any other bus, e.g. udp in a test namespace).
//
// Faults act on the frames an endpoint sends. For each frame five uniform draws are made in a
// fixed order (drop, duplicate, reorder, delay, flip) whatever their outcome, so the fault
// pattern depends only on the seed and the number of frames sent.
//   drop       the frame is not delivered
//   duplicate  the frame is delivered twice in a row
//   reorder    the frame is held back and delivered after the next frame sent
//   delay      the frame is held back and delivered after `delay_frames` further frames
//   flip       one bit of the data (uniformly chosen) is inverted
// Held frames are released by later sends or by flush().
#pragma once

#include "transport/bus.hpp"

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace cfn::transport {

struct FaultConfig {
  std::uint64_t seed = 1;
  double drop = 0.0;        // probabilities in [0, 1]
  double duplicate = 0.0;
  double reorder = 0.0;
  double delay = 0.0;
  double flip = 0.0;
  std::uint32_t delay_frames = 5;
  bool any() const { return drop > 0 || duplicate > 0 || reorder > 0 || delay > 0 || flip > 0; }
};

// Throws TransportError if a probability is outside [0, 1] or delay_frames is 0.
void validate(const FaultConfig& faults, const std::string& where);

// Reads "key=value&key=value" (seed, drop, duplicate, reorder, delay, flip, delay_frames) from
// the query part of a bus spec; throws TransportError naming the spec and the bad item.
FaultConfig parse_faults(const std::string& spec, const std::string& query);

struct FaultCounts {
  std::uint64_t dropped = 0, duplicated = 0, reordered = 0, delayed = 0, flipped = 0;
};

class FaultInjector {
 public:
  explicit FaultInjector(const FaultConfig& faults);
  // The frames to deliver now, in order, for one frame sent (possibly none).
  std::vector<CanFrame> on_send(const CanFrame& frame);
  // Every held-back frame, oldest first (they are no longer held).
  std::vector<CanFrame> flush();
  const FaultCounts& counts() const { return counts_; }

 private:
  double draw();
  FaultConfig faults_;
  std::mt19937_64 rng_;
  struct Held {
    CanFrame frame;
    std::uint32_t sends_left;
  };
  std::vector<Held> held_;
  FaultCounts counts_;
};

// Any bus with faults on what it sends (receiving is the inner bus's).
class FaultyBus final : public Bus {
 public:
  FaultyBus(std::unique_ptr<Bus> inner, const FaultConfig& faults);
  void send(const CanFrame& frame) override;
  std::optional<CanFrame> receive(std::chrono::microseconds timeout) override;
  BusStats stats() const override;
  std::string spec() const override;
  FaultCounts fault_counts() const { return injector_.counts(); }

 private:
  std::unique_ptr<Bus> inner_;
  FaultInjector injector_;
  std::uint64_t sent_ = 0;  // frames given to send(), before faults
};

}  // namespace cfn::transport
