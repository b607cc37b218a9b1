#include "transport/mem_bus.hpp"

#include <map>

namespace cfn::transport {

std::shared_ptr<MemHub> MemHub::named(const std::string& name) {
  static std::mutex registry_mutex;
  static std::map<std::string, std::weak_ptr<MemHub>> registry;
  std::lock_guard<std::mutex> lock(registry_mutex);
  std::shared_ptr<MemHub> hub = registry[name].lock();
  if (!hub) {
    hub = std::make_shared<MemHub>();
    registry[name] = hub;
  }
  return hub;
}

void MemHub::attach(MemBus* bus) {
  std::lock_guard<std::mutex> lock(mutex_);
  endpoints_.push_back(bus);
}

void MemHub::detach(MemBus* bus) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = endpoints_.begin(); it != endpoints_.end(); ++it) {
    if (*it == bus) {
      endpoints_.erase(it);
      break;
    }
  }
}

void MemHub::broadcast(const MemBus* from, const CanFrame& frame) {
  for (MemBus* bus : endpoints_) {
    if (bus != from) bus->deliver(frame);
  }
}

MemBus::MemBus(std::shared_ptr<MemHub> hub, std::string name, FaultConfig faults)
    : hub_(std::move(hub)), name_(std::move(name)), faults_((validate(faults, "mem:" + name_), faults)) {
  hub_->attach(this);
}

MemBus::~MemBus() { hub_->detach(this); }

void MemBus::deliver(const CanFrame& frame) {
  inbox_.push_back(frame);
  ++stats_.received;
  arrived_.notify_all();
}

void MemBus::send(const CanFrame& frame) {
  validate_frame(frame, spec());
  std::lock_guard<std::mutex> lock(hub_->mutex_);
  ++stats_.sent;
  for (const CanFrame& f : faults_.on_send(frame)) hub_->broadcast(this, f);
}

void MemBus::flush_held() {
  std::lock_guard<std::mutex> lock(hub_->mutex_);
  for (const CanFrame& f : faults_.flush()) hub_->broadcast(this, f);
}

std::optional<CanFrame> MemBus::receive(std::chrono::microseconds timeout) {
  std::unique_lock<std::mutex> lock(hub_->mutex_);
  if (!arrived_.wait_for(lock, timeout, [this] { return !inbox_.empty(); })) return std::nullopt;
  CanFrame f = inbox_.front();
  inbox_.pop_front();
  return f;
}

BusStats MemBus::stats() const {
  std::lock_guard<std::mutex> lock(hub_->mutex_);
  return stats_;
}

FaultCounts MemBus::fault_counts() const {
  std::lock_guard<std::mutex> lock(hub_->mutex_);
  return faults_.counts();
}

}  // namespace cfn::transport
