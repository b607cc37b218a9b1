#include "transport/mem_bus.hpp"

#include <map>

namespace cfn::transport {

void validate(const FaultConfig& f, const std::string& where) {
  const std::pair<const char*, double> probabilities[] = {
      {"drop", f.drop}, {"duplicate", f.duplicate}, {"reorder", f.reorder},
      {"delay", f.delay}, {"flip", f.flip}};
  for (const auto& [name, p] : probabilities) {
    if (!(p >= 0.0 && p <= 1.0)) {
      throw TransportError(where + ": fault probability '" + name + "' = " + std::to_string(p) +
                           " is outside [0, 1]");
    }
  }
  if (f.delay_frames == 0) throw TransportError(where + ": delay_frames must be at least 1");
}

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
    : hub_(std::move(hub)), name_(std::move(name)), faults_(faults), rng_(faults.seed) {
  validate(faults_, "mem:" + name_);
  hub_->attach(this);
}

MemBus::~MemBus() { hub_->detach(this); }

double MemBus::draw() {
  // 53 random bits -> [0, 1); independent of the standard library's distribution code.
  return static_cast<double>(rng_() >> 11U) * (1.0 / 9007199254740992.0);
}

void MemBus::deliver(const CanFrame& frame) {
  inbox_.push_back(frame);
  ++stats_.received;
  arrived_.notify_all();
}

void MemBus::send(const CanFrame& frame) {
  validate_frame(frame, spec());
  std::lock_guard<std::mutex> lock(hub_->mutex_);
  ++stats_.sent;
  const bool drop = draw() < faults_.drop;
  const bool duplicate = draw() < faults_.duplicate;
  const bool reorder = draw() < faults_.reorder;
  const bool delay = draw() < faults_.delay;
  const double flip_draw = draw();
  const std::uint64_t flip_bit = rng_();
  CanFrame out = frame;
  if (flip_draw < faults_.flip && out.len > 0) {
    const std::uint64_t bit = flip_bit % (std::uint64_t{out.len} * 8U);
    out.data[bit / 8U] = static_cast<std::uint8_t>(out.data[bit / 8U] ^ (1U << (bit % 8U)));
    ++faults_applied_.flipped;
  }
  // Frames held earlier move one send closer to release; released ones follow this frame.
  std::vector<CanFrame> released;
  for (auto it = held_.begin(); it != held_.end();) {
    if (--it->sends_left == 0) {
      released.push_back(it->frame);
      it = held_.erase(it);
    } else {
      ++it;
    }
  }
  if (drop) {
    ++faults_applied_.dropped;
  } else if (reorder || delay) {
    held_.push_back(Held{out, reorder ? 1U : faults_.delay_frames});
    ++(reorder ? faults_applied_.reordered : faults_applied_.delayed);
  } else {
    hub_->broadcast(this, out);
    if (duplicate) {
      hub_->broadcast(this, out);
      ++faults_applied_.duplicated;
    }
  }
  for (const CanFrame& f : released) hub_->broadcast(this, f);
}

void MemBus::flush_held() {
  std::lock_guard<std::mutex> lock(hub_->mutex_);
  for (const Held& h : held_) hub_->broadcast(this, h.frame);
  held_.clear();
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
  return faults_applied_;
}

}  // namespace cfn::transport
