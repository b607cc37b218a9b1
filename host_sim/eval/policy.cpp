#include "host_sim/eval/policy.hpp"

#include "firmware/core/nn/network.hpp"
#include "firmware/node/network_pilots.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "host_sim/eval/pilot_gains.hpp"
#include "host_sim/learn/dataset.hpp"
#include "host_sim/learn/model_file.hpp"
#include "tools/export/exporter.hpp"
#include "tools/export/firmware_view.hpp"
#include "tools/export/float_forward.hpp"

#include <algorithm>
#include <cmath>
#include <system_error>

namespace cfn::eval {
namespace fs = std::filesystem;
namespace {

// The caller's perception network and filter; a policy brings its own Cfn slot.
node::Networks perception_only(node::Networks networks) {
  networks.cfn = nullptr;
  return networks;
}

void require_file(const PolicySpec& s, const fs::path& file, const char* what) {
  std::error_code ec;
  if (file.empty()) throw PolicyError("policy " + s.name + ": no " + what + " given");
  if (!fs::is_regular_file(file, ec)) {
    throw PolicyError("policy " + s.name + ": " + what + " " + file.string() + " is absent");
  }
}

learn::NetworkWeights load_cfn_weights(const PolicySpec& s) {
  require_file(s, s.model, "model file");
  try {
    return exporter::load_model_weights(exporter::NetId::Cfn, s.model.string());
  } catch (const std::exception& e) {
    throw PolicyError("policy " + s.name + ": " + e.what());
  }
}

// The firmware's PID1 or PID2, with its gains from a pilot gains file when the policy names one.
class PidPolicy final : public Policy {
 public:
  explicit PidPolicy(PolicySpec s) : Policy(std::move(s)) {
    if (spec().model.empty()) return;
    require_file(spec(), spec().model, "pilot gains file");
    try {
      if (spec().kind == PolicyKind::Pid1)
        config_.pilots.pid1 = read_pilot_gains(spec().model, pilot::default_pid1_gains());
      else
        config_.pilots.pid2 = read_pilot_gains(spec().model, pilot::default_pid2_gains());
    } catch (const PilotGainsError& e) {
      throw PolicyError("policy " + spec().name + ": " + e.what());
    }
  }
  std::string pilot() const override { return spec().kind == PolicyKind::Pid1 ? "pid1" : "pid2"; }
  std::unique_ptr<bridge::FcLink> firmware(const node::Networks& networks) const override {
    return std::make_unique<bridge::InProcessLink>(config_, perception_only(networks));
  }

 private:
  fc::Config config_;
};

// An in-process firmware whose Cfn slot runs `State` (declared before the node that points at it).
template <typename State>
class SlotLink final : public bridge::FcLink {
 public:
  template <typename... A>
  SlotLink(const node::Networks& networks, pilot::NetworkLink (*link_of)(State&), A&&... args)
      : state_(std::make_unique<State>(std::forward<A>(args)...)) {
    fc::Config config;
    config.pilots.cfn = link_of(*state_);
    link_ = std::make_unique<bridge::InProcessLink>(config, perception_only(networks));
  }
  bridge::FcResponse step(const bridge::FcRequest& r) override { return link_->step(r); }
  void begin_run(const fs::path& log) override { link_->begin_run(log); }

 private:
  std::unique_ptr<State> state_;
  std::unique_ptr<bridge::InProcessLink> link_;
};

class Int8CfnPolicy final : public Policy {
 public:
  explicit Int8CfnPolicy(PolicySpec s) : Policy(std::move(s)) {
    const learn::NetworkWeights w = load_cfn_weights(spec());
    require_file(spec(), spec().calib, "calibration file");
    try {
      q_ = exporter::quantize_for_firmware(exporter::NetId::Cfn, w,
                                           exporter::load_calibration(exporter::NetId::Cfn, spec().calib.string()));
    } catch (const std::exception& e) {
      throw PolicyError("policy " + spec().name + ": " + e.what());
    }
    // The firmware's view of the constants, as generate_c_arrays would write them.
    model_ = exporter::firmware_view<spec::cfn_net::kLayers.size()>(q_, inputs_);
  }
  std::string pilot() const override { return "cfn"; }
  std::unique_ptr<bridge::FcLink> firmware(const node::Networks& networks) const override {
    return std::make_unique<SlotLink<node::CfnPilotState>>(networks, &node::cfn_pilot_link, model_);
  }

 private:
  exporter::QuantizedNetwork q_;
  std::vector<nn::InputQuantization> inputs_;
  nn::CfnModel model_{};
};

struct FloatCfnState {
  explicit FloatCfnState(const learn::NetworkWeights& w) : net(w) {}
  const learn::NetworkWeights& net;
};

pilot::PilotStatus step_float_cfn(void* state, const pilot::PilotInput& input, ctl::Sticks& sticks) {
  const auto& s = *static_cast<FloatCfnState*>(state);
  std::int32_t raw[spec::cfn_net::kInputs];
  node::cfn_inputs(input, raw);
  std::vector<float> x(spec::cfn_net::kInputs);
  for (int i = 0; i < spec::cfn_net::kInputs; ++i) x[static_cast<std::size_t>(i)] = static_cast<float>(raw[i] / 65536.0);
  const std::vector<float> y = exporter::forward(s.net, x);
  auto q16 = [&](std::size_t i) {
    const double v = std::clamp(static_cast<double>(y[i]), -30000.0, 30000.0);
    return fx::Q16::from_raw(static_cast<std::int32_t>(std::lround(v * 65536.0)));
  };
  sticks = ctl::clamp_sticks(ctl::Sticks{q16(0), q16(1), q16(2), q16(3)});
  return pilot::PilotStatus::Ok;
}

pilot::NetworkLink float_cfn_link(FloatCfnState& s) { return pilot::NetworkLink{&step_float_cfn, &s}; }

class FloatCfnPolicy final : public Policy {
 public:
  explicit FloatCfnPolicy(PolicySpec s) : Policy(std::move(s)), weights_(load_cfn_weights(spec())) {}
  std::string pilot() const override { return "cfn"; }
  std::unique_ptr<bridge::FcLink> firmware(const node::Networks& networks) const override {
    return std::make_unique<SlotLink<FloatCfnState>>(networks, &float_cfn_link, weights_);
  }

 private:
  learn::NetworkWeights weights_;
};

template <std::size_t N>
void view_layers(const exporter::QuantizedNetwork& q, std::array<nn::QuantizedLayer, N>& out) {
  for (std::size_t i = 0; i < N; ++i) {
    const auto& d = q.layers[i];
    out[i] = nn::QuantizedLayer{d.weights.data(), d.bias.data(), d.multiplier.data(), d.shift.data(),
                                d.input.zero_point, d.output.zero_point};
  }
}

}  // namespace

struct End2EndInt8::Data {
  exporter::QuantizedEnd2End q;
  std::array<nn::QuantizedLayer, spec::end2end::kTrunk.size()> trunk{};
  std::array<nn::QuantizedLayer, spec::end2end::kHead.size()> head{};
  std::vector<nn::InputQuantization> head_inputs;  // per head input (the trunk part is unused)
  nn::IoQuantization head_io{};
};

struct End2EndInt8::Buffers {
  nn::ActivationArena<nn::kPerceptionBufferBytes> arena{};
  std::array<int8_t, nn::kFrameBytes> frame{};
  std::array<int8_t, spec::end2end::kJoined> joined{};
  std::array<int8_t, spec::kStickValues> out{};
};

End2EndInt8::End2EndInt8(exporter::QuantizedEnd2End q) : data_(std::make_shared<Data>()) {
  auto& d = *data_;
  d.q = std::move(q);
  view_layers(d.q.trunk, d.trunk);
  view_layers(d.q.head, d.head);
  for (const auto& in : d.q.head.inputs) d.head_inputs.push_back({in.quant.zero_point, in.from_q16.multiplier, in.from_q16.shift});
  if (d.head_inputs.size() != static_cast<std::size_t>(spec::end2end::kJoined)) {
    throw PolicyError("End2End: the head has " + std::to_string(d.head_inputs.size()) + " input quantizations, not " +
                      std::to_string(spec::end2end::kJoined));
  }
  d.head_io = {0, 0, 0, d.q.head.output.zero_point, d.q.head.output_to_q16.multiplier, d.q.head.output_to_q16.shift};
}

End2EndInt8::End2EndInt8(const End2EndInt8& other) : data_(other.data_) {}
End2EndInt8::~End2EndInt8() = default;

const exporter::QuantizedEnd2End& End2EndInt8::quantized() const { return data_->q; }
const std::array<int8_t, spec::kStickValues>& End2EndInt8::raw_output() const { return buf_->out; }

nn::Status End2EndInt8::infer(const uint8_t* frame, const int32_t state_q16[spec::kStateValues],
                              int32_t taer_q16[spec::kStickValues], bool new_frame) {
  if (!buf_) buf_ = std::make_unique<Buffers>();
  auto& b = *buf_;
  const auto& d = *data_;
  constexpr std::size_t kTrunkOut = static_cast<std::size_t>(spec::perception::kTrunkOut);
  nn::Status st = nn::Status::Ok;
  if (new_frame || !have_trunk_) {  // the trunk's output stays in joined[0, kTrunkOut) for later steps
    for (std::size_t i = 0; i < nn::kFrameBytes; ++i) b.frame[i] = static_cast<int8_t>(int32_t{frame[i]} - 128);
    st = nn::run_network(spec::end2end::kTrunk, d.trunk.data(), b.frame.data(), b.joined.data(), b.arena);
    have_trunk_ = st == nn::Status::Ok;
    if (st != nn::Status::Ok) return st;
  }
  for (std::size_t j = 0; j < static_cast<std::size_t>(spec::kStateValues); ++j) {
    b.joined[kTrunkOut + j] = nn::quantize_q16(state_q16[j], d.head_inputs[kTrunkOut + j]);
  }
  st = nn::run_network(spec::end2end::kHead, d.head.data(), b.joined.data(), b.out.data(), b.arena);
  if (st != nn::Status::Ok) return st;
  for (std::size_t i = 0; i < b.out.size(); ++i) taer_q16[i] = nn::dequantize_q16(b.out[i], d.head_io);
  return nn::Status::Ok;
}

namespace {

struct End2EndState {
  explicit End2EndState(const End2EndInt8& n) : net(n) {}
  End2EndInt8 net;
  const node::FcNode* node = nullptr;
  bool seen_frame = false;
  std::uint32_t last_frame_index = 0;
  std::uint32_t errors = 0;
};

pilot::PilotStatus step_end2end(void* state, const pilot::PilotInput& input, ctl::Sticks& sticks) {
  auto& s = *static_cast<End2EndState*>(state);
  std::int32_t raw[spec::cfn_net::kInputs];
  node::cfn_inputs(input, raw);  // its last 5 values are the state
  std::int32_t taer[spec::kStickValues];
  const auto& frame = s.node->last_camera_frame();
  const bool new_frame = !s.seen_frame || frame.frame_index != s.last_frame_index;  // the trunk runs once per frame
  s.seen_frame = true;
  s.last_frame_index = frame.frame_index;
  if (s.net.infer(frame.pixels.data(), raw + spec::kWaypointValues, taer, new_frame) != nn::Status::Ok) {
    ++s.errors;
    return pilot::PilotStatus::Unavailable;
  }
  auto q16 = [&](std::size_t i) { return fx::Q16::from_raw(taer[i]); };
  sticks = ctl::clamp_sticks(ctl::Sticks{q16(0), q16(1), q16(2), q16(3)});
  return pilot::PilotStatus::Ok;
}

class End2EndLink final : public bridge::FcLink {
 public:
  explicit End2EndLink(const End2EndInt8& n) : state_(std::make_unique<End2EndState>(n)) {
    fc::Config config;
    config.pilots.cfn = pilot::NetworkLink{&step_end2end, state_.get()};
    link_ = std::make_unique<bridge::InProcessLink>(config);
    state_->node = &link_->node();
  }
  bridge::FcResponse step(const bridge::FcRequest& r) override { return link_->step(r); }
  void begin_run(const fs::path& log) override { link_->begin_run(log); }

 private:
  std::unique_ptr<End2EndState> state_;
  std::unique_ptr<bridge::InProcessLink> link_;
};

exporter::QuantizedEnd2End load_end2end_int8(const PolicySpec& s) {
  require_file(s, s.model, "model file");
  require_file(s, s.calib, "calibration file");
  try {
    const std::vector<spec::Layer> trunk(spec::end2end::kTrunk.begin(), spec::end2end::kTrunk.end());
    const std::vector<spec::Layer> head(spec::end2end::kHead.begin(), spec::end2end::kHead.end());
    const learn::NetworkWeights w = learn::load_end2end(s.model, trunk, head).weights();
    const learn::Dataset calib = learn::load_dataset(s.calib);
    std::vector<std::vector<float>> rows;
    const std::size_t count = std::min<std::size_t>(calib.size(), 64);
    for (std::size_t k = 0; k < count; ++k) {
      const float* in = calib.input_row(k * calib.size() / count);
      rows.emplace_back(in, in + calib.input_size());
    }
    if (rows.empty()) throw PolicyError("policy " + s.name + ": " + s.calib.string() + " has no calibration rows");
    return exporter::quantize_end2end(w, trunk.size(), rows);
  } catch (const PolicyError&) {
    throw;
  } catch (const std::exception& e) {
    throw PolicyError("policy " + s.name + ": " + e.what());
  }
}

class End2EndPolicy final : public Policy {
 public:
  explicit End2EndPolicy(PolicySpec s) : Policy(std::move(s)), net_(load_end2end_int8(spec())) {}
  std::string pilot() const override { return "cfn"; }
  bool needs_camera() const override { return true; }
  // End2End reads the frame itself; the waypoints (and so perception) play no part.
  std::unique_ptr<bridge::FcLink> firmware(const node::Networks&) const override {
    return std::make_unique<End2EndLink>(net_);
  }

 private:
  End2EndInt8 net_;
};

}  // namespace

PolicySpec parse_policy(const std::string& text, const fs::path& cfn_calib, const fs::path& end2end_calib) {
  PolicySpec s;
  const auto eq = text.find('=');
  s.name = text.substr(0, eq);
  if (eq != std::string::npos) s.model = text.substr(eq + 1);
  s.calib = cfn_calib;
  if (s.name.rfind("pid1", 0) == 0 || s.name.rfind("pid2", 0) == 0) {  // pid1*[=GAINS], pid2*[=GAINS]
    s.kind = s.name.rfind("pid1", 0) == 0 ? PolicyKind::Pid1 : PolicyKind::Pid2;
    if (eq != std::string::npos && s.model.empty())
      throw PolicyError("policy " + s.name + ": give its pilot gains file as " + s.name + "=FILE, or no '='");
    if (s.model.empty() && s.name != "pid1" && s.name != "pid2")
      throw PolicyError("policy " + s.name + ": a renamed PID pilot flies retuned gains: " + s.name + "=GAINS_FILE");
    if (!s.model.empty() && (s.name == "pid1" || s.name == "pid2"))  // a table row "pid2" is the firmware's
      throw PolicyError("policy " + s.name + ": give a retuned pilot its own name, e.g. " + s.name + "-fast=" +
                        s.model.string());
    return s;
  }
  if (s.name == "cfn-float") s.kind = PolicyKind::CfnFloat;
  else if (s.name == "end2end") {
    s.kind = PolicyKind::End2End;
    s.calib = end2end_calib;
  }
  else if (s.name.rfind("cfn", 0) == 0) s.kind = PolicyKind::CfnInt8;
  else throw PolicyError("unknown policy '" + s.name + "' (expected pid1, pid2, pid1*=GAINS, pid2*=GAINS, cfn*=FILE, cfn-float=FILE, end2end=FILE)");
  if (eq == std::string::npos || s.model.empty()) throw PolicyError("policy " + s.name + ": give its model as " + s.name + "=FILE");
  if (s.kind == PolicyKind::CfnInt8) {  // cfn*=MODEL:CALIB: this model's own calibration inputs
    const std::string m = s.model.string();
    const auto colon = m.find(':');
    if (colon != std::string::npos) {
      s.model = m.substr(0, colon);
      s.calib = m.substr(colon + 1);
      if (s.model.empty() || s.calib.empty())
        throw PolicyError("policy " + s.name + ": expected " + s.name + "=MODEL.cfnm:CALIB.txt, got '" + m + "'");
    }
  }
  return s;
}

std::shared_ptr<const Policy> Policy::load(const PolicySpec& spec) {
  switch (spec.kind) {
    case PolicyKind::Pid1:
    case PolicyKind::Pid2: return std::make_shared<PidPolicy>(spec);
    case PolicyKind::CfnInt8: return std::make_shared<Int8CfnPolicy>(spec);
    case PolicyKind::CfnFloat: return std::make_shared<FloatCfnPolicy>(spec);
    case PolicyKind::End2End: return std::make_shared<End2EndPolicy>(spec);
  }
  throw PolicyError("policy " + spec.name + ": unknown kind");
}

}  // namespace cfn::eval
