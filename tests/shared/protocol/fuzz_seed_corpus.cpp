// Writes the seed corpus of the reassembler fuzz target: valid frame sequences of catalog
// messages (single-frame, two-frame, the 49-frame camera transfer, interleaved sources).
// Usage: cfn_protocol_fuzz_seeds <output directory>
#include "shared/protocol/messages.hpp"
#include "tests/shared/protocol/fuzz_format.hpp"

#include <cstdio>
#include <string>
#include <vector>

namespace {

using namespace cfn::proto;

template <typename Msg>
void append(std::vector<std::uint8_t>& out, const Msg& msg, std::uint8_t tid, std::uint8_t source) {
  static std::uint8_t payload[kMaxPayloadSize];
  const std::size_t n = encode(msg, payload, sizeof payload);
  TransferSegmenter seg = make_segmenter<Msg>(tid, payload, n, kCanFdMaxLength, source);
  Frame f;
  std::uint8_t record[80];
  while (seg.next(f)) {
    const std::size_t k = fuzz::write_record(f, 1, record, sizeof record);
    out.insert(out.end(), record, record + k);
  }
}

bool write(const std::string& dir, const char* name, const std::vector<std::uint8_t>& bytes) {
  const std::string path = dir + "/" + name;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <output directory>\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  std::vector<std::uint8_t> clock{0}, telemetry{0}, camera{0}, mixed{fuzz::kFlagRoundTrip};
  for (std::uint8_t i = 0; i < 3; ++i) append(clock, ClockTick{i, i * 2000ULL}, i, kHostNodeId);
  PilotTelemetry t;
  t.taer_q16 = {1, 2, 3, 4};
  append(telemetry, t, 5, kFlightControllerNodeId);
  static CameraFrame image;
  for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = static_cast<std::uint8_t>(i);
  append(camera, image, 31, kHostNodeId);
  append(mixed, Imu{}, 0, kHostNodeId);
  append(mixed, MotorCommand{}, 1, kFlightControllerNodeId);
  append(mixed, GroundTruthWaypoints{}, 2, kHostNodeId);
  append(mixed, FirmwareStatus{}, 3, kFlightControllerNodeId);
  append(mixed, ModeCommand{}, 4, kHostNodeId);
  const bool ok = write(dir, "clock", clock) && write(dir, "telemetry", telemetry) &&
                  write(dir, "camera", camera) && write(dir, "mixed", mixed);
  if (!ok) std::fprintf(stderr, "%s: cannot write the corpus\n", dir.c_str());
  return ok ? 0 : 1;
}
