#include "host_sim/eval/policy.hpp"

#include "firmware/core/nn/network.hpp"
#include "firmware/node/network_pilots.hpp"
#include "host_sim/bridge/in_process_link.hpp"
#include "tools/export/exporter.hpp"
#include "tools/export/float_forward.hpp"

#include <algorithm>
#include <cmath>
#include <system_error>

namespace cfn::eval {
namespace fs = std::filesystem;
namespace {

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

class PidPolicy final : public Policy {
 public:
  explicit PidPolicy(PolicySpec s) : Policy(std::move(s)) {}
  std::string pilot() const override { return spec().kind == PolicyKind::Pid1 ? "pid1" : "pid2"; }
  std::unique_ptr<bridge::FcLink> firmware() const override { return std::make_unique<bridge::InProcessLink>(); }
};

// An in-process firmware whose Cfn slot runs `State` (declared before the node that points at it).
template <typename State>
class SlotLink final : public bridge::FcLink {
 public:
  template <typename... A>
  SlotLink(pilot::NetworkLink (*link_of)(State&), A&&... args) : state_(std::make_unique<State>(std::forward<A>(args)...)) {
    fc::Config config;
    config.pilots.cfn = link_of(*state_);
    link_ = std::make_unique<bridge::InProcessLink>(config);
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
    for (std::size_t i = 0; i < model_.layers.size(); ++i) {
      const auto& d = q_.layers[i];
      model_.layers[i] = nn::QuantizedLayer{d.weights.data(), d.bias.data(), d.multiplier.data(), d.shift.data(),
                                            d.input.zero_point, d.output.zero_point};
    }
    for (const auto& in : q_.inputs) inputs_.push_back({in.quant.zero_point, in.from_q16.multiplier, in.from_q16.shift});
    model_.io = {q_.input.zero_point,  q_.input_from_q16.multiplier, q_.input_from_q16.shift,
                 q_.output.zero_point, q_.output_to_q16.multiplier, q_.output_to_q16.shift};
    model_.inputs = inputs_.data();
    model_.input_count = static_cast<int32_t>(inputs_.size());
    model_.model_hash = exporter::model_hash(q_);
    model_.format_version = nn::kWeightsFormatVersion;
  }
  std::string pilot() const override { return "cfn"; }
  std::unique_ptr<bridge::FcLink> firmware() const override {
    return std::make_unique<SlotLink<node::CfnPilotState>>(&node::cfn_pilot_link, model_);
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
  std::unique_ptr<bridge::FcLink> firmware() const override {
    return std::make_unique<SlotLink<FloatCfnState>>(&float_cfn_link, weights_);
  }

 private:
  learn::NetworkWeights weights_;
};

}  // namespace

PolicySpec parse_policy(const std::string& text, const fs::path& cfn_calib) {
  PolicySpec s;
  const auto eq = text.find('=');
  s.name = text.substr(0, eq);
  if (eq != std::string::npos) s.model = text.substr(eq + 1);
  s.calib = cfn_calib;
  if (s.name == "pid1" || s.name == "pid2") {
    s.kind = s.name == "pid1" ? PolicyKind::Pid1 : PolicyKind::Pid2;
    if (!s.model.empty()) throw PolicyError("policy " + s.name + ": the PID pilots take no model file");
    return s;
  }
  if (s.name == "cfn-float") s.kind = PolicyKind::CfnFloat;
  else if (s.name == "end2end") s.kind = PolicyKind::End2End;
  else if (s.name.rfind("cfn", 0) == 0) s.kind = PolicyKind::CfnInt8;
  else throw PolicyError("unknown policy '" + s.name + "' (expected pid1, pid2, cfn*=FILE, cfn-float=FILE, end2end=FILE)");
  if (eq == std::string::npos || s.model.empty()) throw PolicyError("policy " + s.name + ": give its model as " + s.name + "=FILE");
  return s;
}

std::shared_ptr<const Policy> Policy::load(const PolicySpec& spec) {
  switch (spec.kind) {
    case PolicyKind::Pid1:
    case PolicyKind::Pid2: return std::make_shared<PidPolicy>(spec);
    case PolicyKind::CfnInt8: return std::make_shared<Int8CfnPolicy>(spec);
    case PolicyKind::CfnFloat: return std::make_shared<FloatCfnPolicy>(spec);
    case PolicyKind::End2End:
      require_file(spec, spec.model, "model file");
      throw PolicyError("policy " + spec.name + ": the End2End baseline is not built in this version");
  }
  throw PolicyError("policy " + spec.name + ": unknown kind");
}

}  // namespace cfn::eval
