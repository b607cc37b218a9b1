// In-process CAN bus for tests: endpoints of one named hub see each other's frames (never
// their own), with deterministic fault injection drawn from a seeded generator per endpoint.
//
// Faults act on the frames an endpoint sends. For each frame five uniform draws are made in a
// fixed order (drop, duplicate, reorder, delay, flip) whatever their outcome, so the fault
// pattern depends only on the seed and the number of frames sent.
//   drop       the frame is not delivered
//   duplicate  the frame is delivered twice in a row
//   reorder    the frame is held back and delivered after the next frame sent
//   delay      the frame is held back and delivered after `delay_frames` further frames
//   flip       one bit of the data (uniformly chosen) is inverted
// Held frames are released by later sends or by flush_held().
#pragma once

#include "transport/bus.hpp"

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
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
};

// Throws TransportError if a probability is outside [0, 1] or delay_frames is 0.
void validate(const FaultConfig& faults, const std::string& where);

struct FaultCounts {
  std::uint64_t dropped = 0, duplicated = 0, reordered = 0, delayed = 0, flipped = 0;
};

class MemHub;

class MemBus final : public Bus {
 public:
  MemBus(std::shared_ptr<MemHub> hub, std::string name, FaultConfig faults = {});
  ~MemBus() override;
  MemBus(const MemBus&) = delete;
  MemBus& operator=(const MemBus&) = delete;

  void send(const CanFrame& frame) override;
  std::optional<CanFrame> receive(std::chrono::microseconds timeout) override;
  BusStats stats() const override;
  std::string spec() const override { return "mem:" + name_; }

  // Delivers every held-back (reordered/delayed) frame now, oldest first.
  void flush_held();
  FaultCounts fault_counts() const;

 private:
  friend class MemHub;
  void deliver(const CanFrame& frame);  // called by the hub with its lock held
  double draw();

  std::shared_ptr<MemHub> hub_;
  std::string name_;
  FaultConfig faults_;
  std::mt19937_64 rng_;
  struct Held {
    CanFrame frame;
    std::uint32_t sends_left;
  };
  std::vector<Held> held_;  // guarded by the hub mutex
  std::deque<CanFrame> inbox_;
  std::condition_variable arrived_;
  BusStats stats_;
  FaultCounts faults_applied_;
};

// A named hub; endpoints created with open_bus("mem:<name>") in one process share it.
class MemHub {
 public:
  // The hub of `name`, created on first use and kept alive by its endpoints.
  static std::shared_ptr<MemHub> named(const std::string& name);

 private:
  friend class MemBus;
  void attach(MemBus* bus);
  void detach(MemBus* bus);
  void broadcast(const MemBus* from, const CanFrame& frame);  // lock held

  mutable std::mutex mutex_;
  std::vector<MemBus*> endpoints_;
};

}  // namespace cfn::transport
