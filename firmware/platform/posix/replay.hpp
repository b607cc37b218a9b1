// Replay of a recorded SIL bus: the host-to-firmware frames of a candump log are fed into a
// fresh firmware node (FcNodeFrames, the code fc_sil runs), and every frame it sends is compared,
// in order, with the firmware frames of the recording. A recorded SIL flight replays with zero
// differences; the first difference names the recording's line, the expected and the replayed
// frame (candump notation).
//
// Which frames are the firmware's: those whose Cyphal source node-ID is `fc_node_id`; all other
// frames are offered to the node (it ignores and counts what it does not read).
#pragma once

#include "firmware/core/fc/flight_controller.hpp"

#include <cstdint>
#include <istream>
#include <optional>
#include <string>

namespace cfn::sil {

struct ReplayDifference {
  std::uint64_t line = 0;  // line of the expected frame in the recording (0: past its end)
  std::string expected;    // recorded frame, e.g. "0C80C80A##1..." ("<none>" past the end)
  std::string got;         // replayed frame ("<none>" when the node sent nothing more)
};

struct ReplayReport {
  std::uint64_t host_frames = 0;      // frames fed to the node
  std::uint64_t expected_frames = 0;  // firmware frames in the recording
  std::uint64_t replayed_frames = 0;  // frames the node sent
  std::uint64_t steps = 0;
  std::uint64_t differences = 0;      // positions where expected and replayed differ
  std::optional<ReplayDifference> first;
  bool identical() const { return differences == 0; }
};

// Throws transport::CandumpError naming source_name:line for a bad line.
ReplayReport replay(std::istream& recording, const std::string& source_name,
                    std::uint8_t fc_node_id = 10, const fc::Config& config = fc::Config{});

// "replay: N host frames, M firmware frames, identical" or the first difference, one line each.
std::string describe(const ReplayReport& report, const std::string& source_name);

}  // namespace cfn::sil
