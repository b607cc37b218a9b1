#include "firmware/core/nn/network.hpp"

namespace cfn::nn {

uint64_t fnv1a64_int8(uint64_t h, const int8_t* data, int32_t count) {
  for (int32_t i = 0; i < count; ++i) {
    h ^= static_cast<uint64_t>(static_cast<uint8_t>(data[i]));
    h *= kFnvPrime;
  }
  return h;
}

uint64_t fnv1a64_int32(uint64_t h, const int32_t* data, int32_t count) {
  for (int32_t i = 0; i < count; ++i) {
    const uint32_t v = static_cast<uint32_t>(data[i]);
    for (uint32_t b = 0; b < 4; ++b) {  // little-endian byte order, independent of the target
      h ^= static_cast<uint64_t>((v >> (8 * b)) & 0xFFu);
      h *= kFnvPrime;
    }
  }
  return h;
}

int8_t quantize_q16(int32_t raw_q16, const InputQuantization& input) {
  int32_t v = requantize(raw_q16, input.multiplier, input.shift);
  if (v > 1024) v = 1024;  // keeps the zero-point addition exact; saturates below anyway
  if (v < -1024) v = -1024;
  v += input.zero_point;
  if (v < -128) v = -128;
  if (v > 127) v = 127;
  return static_cast<int8_t>(v);
}

int32_t dequantize_q16(int8_t q, const IoQuantization& io) {
  return requantize(int32_t{q} - io.output_zero_point, io.output_multiplier, io.output_shift);
}

Status Perception::infer(const uint8_t frame[kFrameBytes],
                         int32_t waypoints_q16[spec::kWaypointValues]) {
  if (frame == nullptr || waypoints_q16 == nullptr) return Status::NullPointer;
  // The frame goes into the second buffer: layer 0 writes the first one.
  for (std::size_t i = 0; i < kFrameBytes; ++i) {
    arena_.second[i] = static_cast<int8_t>(int32_t{frame[i]} - 128);
  }
  const Status s = run_network(spec::perception::kLayers, model_.layers.data(),
                               arena_.second.data(), output_.data(), arena_);
  if (s != Status::Ok) return s;
  for (int32_t i = 0; i < spec::kWaypointValues; ++i) {
    waypoints_q16[i] = dequantize_q16(output_[static_cast<std::size_t>(i)], model_.io);
  }
  return Status::Ok;
}

Status CfnNet::infer(const int32_t inputs_q16[spec::cfn_net::kInputs],
                     int32_t taer_q16[spec::kStickValues]) {
  if (inputs_q16 == nullptr || taer_q16 == nullptr) return Status::NullPointer;
  if (model_.inputs == nullptr || model_.input_count != spec::cfn_net::kInputs) {
    return Status::BadQuantization;
  }
  for (int32_t i = 0; i < spec::cfn_net::kInputs; ++i) {
    input_[static_cast<std::size_t>(i)] = quantize_q16(inputs_q16[i], model_.inputs[i]);
  }
  const Status s = run_network(spec::cfn_net::kLayers, model_.layers.data(), input_.data(),
                               output_.data(), arena_);
  if (s != Status::Ok) return s;
  for (int32_t i = 0; i < spec::kStickValues; ++i) {
    taer_q16[i] = dequantize_q16(output_[static_cast<std::size_t>(i)], model_.io);
  }
  return Status::Ok;
}

}  // namespace cfn::nn
