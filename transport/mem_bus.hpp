// In-process CAN bus for tests: endpoints of one named hub see each other's frames (never
// their own), with deterministic fault injection drawn from a seeded generator per endpoint.
//
// The faults are FaultInjector's (transport/faults.hpp).
#pragma once

#include "transport/bus.hpp"
#include "transport/faults.hpp"

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <vector>

namespace cfn::transport {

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

  std::shared_ptr<MemHub> hub_;
  std::string name_;
  FaultInjector faults_;  // guarded by the hub mutex
  std::deque<CanFrame> inbox_;
  std::condition_variable arrived_;
  BusStats stats_;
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
