// The policies `cfn eval` compares, as names and model files (experiments are data): each one
// gives a fresh flight controller per race, the firmware node linked in process, with the
// policy's network in the Cfn slot of the pilot table (firmware/core/pilot/pilot_table.hpp).
//
//   pid1, pid2          the firmware's PID pilots (no model)
//   cfn*=FILE.cfnm      a trained CFN model file, quantized at load time with the calibration
//                       inputs (`cfn export`'s scheme, per-input scales) and flown through the
//                       firmware's int8 kernels on a run-time view of those constants
//                       (e.g. `cfn=...`, `cfn-no-buffer=...`); `cfn*=FILE.cfnm:CALIB.txt`
//                       quantizes with that model's own calibration inputs instead of
//                       `--cfn-calib`'s
//   cfn-float=FILE.cfnm the same model file flown in float on the host: the firmware's own
//                       pilot inputs (node::cfn_inputs, Q16.16 -> float) through the float
//                       forward pass, sticks back to Q16.16 — the int8/float comparison differs
//                       in the network arithmetic only
//   end2end=FILE.cfnm   the End2End baseline (image + state -> TAER, learn's End2EndModel file),
//                       quantized at load time (trunk as perception, the state joined with its
//                       own scales, exporter::quantize_end2end) on calibration rows from a
//                       dataset file, flown through the firmware kernels (nn::run_network)
//                       on the node's latest camera frame
//
// A policy whose model file is absent, unreadable or of the wrong shape is refused with a
// PolicyError naming the policy and the file; `cfn eval` reports it in the table.
#pragma once

#include "firmware/core/nn/kernels.hpp"
#include "firmware/node/fc_node.hpp"
#include "host_sim/bridge/fc_link.hpp"
#include "shared/nn/network_spec.hpp"
#include "tools/export/quantizer.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace cfn::eval {

class PolicyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class PolicyKind { Pid1, Pid2, CfnInt8, CfnFloat, End2End };

struct PolicySpec {
  std::string name;  // the table's label
  PolicyKind kind = PolicyKind::Pid1;
  std::filesystem::path model;  // the PID pilots: a pilot gains file, or empty for the firmware's
  std::filesystem::path calib;  // int8 CFN: calibration text; End2End: a dataset file
};

// "pid1", "pid2", "NAME=FILE" with NAME cfn-float, end2end or starting with cfn (int8), or
// starting with pid1 or pid2 (FILE then a pilot gains file, host_sim/eval/pilot_gains.hpp).
// Throws PolicyError on an unknown name or a missing "=FILE".
PolicySpec parse_policy(const std::string& text, const std::filesystem::path& cfn_calib,
                        const std::filesystem::path& end2end_calib = {});

class Policy {
 public:
  // Loads the model (checks the file: present, readable, the spec's shapes). Throws PolicyError.
  static std::shared_ptr<const Policy> load(const PolicySpec& spec);
  virtual ~Policy() = default;
  const PolicySpec& spec() const { return spec_; }
  // The firmware pilot RaceOptions::pilot names: pid1 | pid2 | cfn.
  virtual std::string pilot() const = 0;
  // A fresh flight controller for one race. networks.perception, when set, is the run-time
  // perception network the firmware infers waypoints with (RaceOptions::perception); the
  // compiled-in one otherwise. networks.cfn is ignored: a policy brings its own Cfn slot.
  virtual std::unique_ptr<bridge::FcLink> firmware(const node::Networks& networks) const = 0;
  // Whether the race needs the camera (End2End reads frames).
  virtual bool needs_camera() const { return false; }

 protected:
  explicit Policy(PolicySpec spec) : spec_(std::move(spec)) {}

 private:
  PolicySpec spec_;
};

// The End2End network in int8 on the firmware kernels (nn::run_network): the frame's pixels
// p - 128 through the trunk, the trunk's int8 output joined with the state (each value its own
// InputQuantization), the head, the sticks back to Q16.16. Copies share the constants and get
// their own arena.
class End2EndInt8 {
 public:
  explicit End2EndInt8(exporter::QuantizedEnd2End q);
  End2EndInt8(const End2EndInt8& other);
  ~End2EndInt8();
  // frame: 64 x 48 gray; state: roll, pitch, body velocity x, y, z (Q16.16). new_frame = false
  // reuses the trunk's output of the previous frame (the head runs on the fresh state).
  nn::Status infer(const uint8_t* frame, const int32_t state_q16[spec::kStateValues],
                   int32_t taer_q16[spec::kStickValues], bool new_frame = true);
  const std::array<int8_t, spec::kStickValues>& raw_output() const;
  const exporter::QuantizedEnd2End& quantized() const;

 private:
  struct Data;
  struct Buffers;
  std::shared_ptr<Data> data_;
  std::unique_ptr<Buffers> buf_;
  bool have_trunk_ = false;
};

}  // namespace cfn::eval
