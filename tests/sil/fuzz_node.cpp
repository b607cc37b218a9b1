// libFuzzer target for the firmware node at frame level (FcNodeFrames): arbitrary frame
// sequences, in the reassembler fuzz target's record format, into one node. The node must never
// crash, read out of bounds or hit undefined behaviour; it answers only ClockTicks, never more
// than its outbox holds, and its step counter never goes backwards.
#include "firmware/node/fc_node_frames.hpp"
#include "tests/shared/protocol/fuzz_format.hpp"

#include <cstdint>
#include <cstdlib>
#include <memory>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static auto node = std::make_unique<cfn::node::FcNodeFrames>(cfn::fc::Config{});
  node = std::make_unique<cfn::node::FcNodeFrames>(cfn::fc::Config{});  // fresh per input
  std::size_t pos = 1;  // byte 0: flags of the shared format (unused here)
  std::uint32_t steps = 0;
  while (pos + 5 <= size) {
    cfn::proto::Frame f;
    const std::uint8_t header = data[pos];
    f.size = cfn::proto::dlc_to_length(header & 0x0FU);
    f.can_id = 0;
    for (unsigned i = 0; i < 4; ++i) f.can_id |= std::uint32_t{data[pos + 1 + i]} << (8U * i);
    pos += 5;
    if (pos + f.size > size) break;
    for (std::size_t i = 0; i < f.size; ++i) f.data[i] = data[pos + i];
    pos += f.size;
    const cfn::node::Outbox& out = node->on_frame(f);
    if (out.count > cfn::node::Outbox::kCapacity) std::abort();
    if (node->node().steps() < steps) std::abort();
    steps = node->node().steps();
  }
  return 0;
}
