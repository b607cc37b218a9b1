#include "transport/faults.hpp"

#include <cstdlib>
#include <utility>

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

namespace {

double parse_probability(const std::string& spec, const std::string& key, const std::string& value) {
  char* end = nullptr;
  const double p = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0') {
    throw TransportError("bus spec '" + spec + "': " + key + "='" + value + "' is not a number");
  }
  return p;
}

}  // namespace

FaultConfig parse_faults(const std::string& spec, const std::string& query) {
  FaultConfig faults;
  std::size_t start = 0;
  while (start <= query.size()) {
    const std::size_t amp = query.find('&', start);
    const std::string item = query.substr(start, amp == std::string::npos ? std::string::npos : amp - start);
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) throw TransportError("bus spec '" + spec + "': '" + item + "' is not key=value");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    if (key == "seed") faults.seed = std::strtoull(value.c_str(), nullptr, 10);
    else if (key == "drop") faults.drop = parse_probability(spec, key, value);
    else if (key == "duplicate") faults.duplicate = parse_probability(spec, key, value);
    else if (key == "reorder") faults.reorder = parse_probability(spec, key, value);
    else if (key == "delay") faults.delay = parse_probability(spec, key, value);
    else if (key == "flip") faults.flip = parse_probability(spec, key, value);
    else if (key == "delay_frames") faults.delay_frames = static_cast<std::uint32_t>(std::strtoul(value.c_str(), nullptr, 10));
    else throw TransportError("bus spec '" + spec + "': unknown fault '" + key +
                              "' (seed, drop, duplicate, reorder, delay, flip, delay_frames)");
    if (amp == std::string::npos) break;
    start = amp + 1;
  }
  validate(faults, spec);
  return faults;
}

FaultInjector::FaultInjector(const FaultConfig& faults) : faults_(faults), rng_(faults.seed) {}

double FaultInjector::draw() {
  // 53 random bits -> [0, 1); independent of the standard library's distribution code.
  return static_cast<double>(rng_() >> 11U) * (1.0 / 9007199254740992.0);
}

std::vector<CanFrame> FaultInjector::on_send(const CanFrame& frame) {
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
    ++counts_.flipped;
  }
  // Frames held earlier move one send closer to release; released ones follow this frame.
  std::vector<CanFrame> deliver;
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
    ++counts_.dropped;
  } else if (reorder || delay) {
    held_.push_back(Held{out, reorder ? 1U : faults_.delay_frames});
    ++(reorder ? counts_.reordered : counts_.delayed);
  } else {
    deliver.push_back(out);
    if (duplicate) {
      deliver.push_back(out);
      ++counts_.duplicated;
    }
  }
  deliver.insert(deliver.end(), released.begin(), released.end());
  return deliver;
}

std::vector<CanFrame> FaultInjector::flush() {
  std::vector<CanFrame> out;
  for (const Held& h : held_) out.push_back(h.frame);
  held_.clear();
  return out;
}

FaultyBus::FaultyBus(std::unique_ptr<Bus> inner, const FaultConfig& faults)
    : inner_(std::move(inner)), injector_(faults) {
  if (!inner_) throw TransportError("FaultyBus: no bus");
}

void FaultyBus::send(const CanFrame& frame) {
  validate_frame(frame, spec());
  ++sent_;
  for (const CanFrame& f : injector_.on_send(frame)) inner_->send(f);
}

std::optional<CanFrame> FaultyBus::receive(std::chrono::microseconds timeout) { return inner_->receive(timeout); }

BusStats FaultyBus::stats() const {
  BusStats s = inner_->stats();
  s.sent = sent_;
  return s;
}

std::string FaultyBus::spec() const { return inner_->spec() + " (with faults)"; }

}  // namespace cfn::transport
