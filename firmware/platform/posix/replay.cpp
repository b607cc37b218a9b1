#include "firmware/platform/posix/replay.hpp"

#include "firmware/node/fc_node_frames.hpp"
#include "transport/candump.hpp"

#include <deque>
#include <memory>

namespace cfn::sil {
namespace {

std::string frame_text(const transport::CanFrame& f) {
  // The candump record without timestamp and interface: "<id>##<flags><data>".
  const std::string line = transport::format_candump_line({0, "x", f});
  const auto pos = line.find(" x ");
  return pos == std::string::npos ? line : line.substr(pos + 3);
}

std::uint8_t source_of(const transport::CanFrame& f) { return static_cast<std::uint8_t>(f.id & 0x7FU); }

}  // namespace

ReplayReport replay(std::istream& in, const std::string& source_name, std::uint8_t fc_node_id,
                    const fc::Config& config) {
  ReplayReport rep;
  auto node = std::make_unique<node::FcNodeFrames>(config, fc_node_id);
  std::deque<transport::CanFrame> got;  // sent by the node, not yet compared
  struct Expected {
    std::uint64_t line;
    transport::CanFrame frame;
  };
  std::deque<Expected> expected;  // recorded firmware frames, not yet compared

  auto note = [&](std::uint64_t line, const std::string& e, const std::string& g) {
    ++rep.differences;
    if (!rep.first) rep.first = ReplayDifference{line, e, g};
  };
  auto compare = [&] {
    while (!got.empty() && !expected.empty()) {
      if (got.front() != expected.front().frame)
        note(expected.front().line, frame_text(expected.front().frame), frame_text(got.front()));
      got.pop_front();
      expected.pop_front();
    }
  };

  // The reader is bounded and refuses a cut last line, so a truncated recording is an error
  // naming its line, never a shorter run that replays as "identical".
  transport::CandumpReader reader(in, source_name);
  while (auto rec = reader.next()) {
    const std::uint64_t line = reader.line_number();
    const transport::CanFrame& f = rec->frame;
    if (f.extended && source_of(f) == fc_node_id) {
      ++rep.expected_frames;
      expected.push_back({line, f});
    } else {
      // The node answers a host frame only after the firmware's recorded answer to the
      // previous step is complete, as on the bus; compare what is due first.
      compare();
      ++rep.host_frames;
      proto::Frame pf;
      bool ours = true;
      try {
        pf = transport::to_protocol(f);
      } catch (const transport::TransportError&) {
        ours = false;
      }
      if (!ours) continue;
      const std::uint32_t before = node->node().steps();
      const node::Outbox& out = node->on_frame(pf);
      if (node->node().steps() != before) ++rep.steps;
      for (std::size_t i = 0; i < out.count; ++i) {
        got.push_back(transport::from_protocol(out.frames[i]));
        ++rep.replayed_frames;
      }
    }
    compare();
  }
  compare();
  if (reader.records() == 0) {
    throw transport::CandumpError(source_name + ": no records (an empty recording replays nothing)");
  }
  for (const auto& e : expected) note(e.line, frame_text(e.frame), "<none>");
  for (const auto& g : got) note(0, "<none>", frame_text(g));
  return rep;
}

std::string describe(const ReplayReport& r, const std::string& source_name) {
  std::string s = "replay " + source_name + ": " + std::to_string(r.host_frames) + " host frames, " +
                  std::to_string(r.steps) + " steps, " + std::to_string(r.expected_frames) +
                  " firmware frames recorded, " + std::to_string(r.replayed_frames) + " replayed: ";
  if (r.identical()) return s + "identical";
  s += std::to_string(r.differences) + " difference(s); first at ";
  s += r.first->line ? source_name + ":" + std::to_string(r.first->line) : std::string("end of recording");
  s += ": expected " + r.first->expected + ", got " + r.first->got;
  return s;
}

}  // namespace cfn::sil
