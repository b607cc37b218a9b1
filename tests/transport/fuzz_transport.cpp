// libFuzzer target for the host's bus decoders: the candump reader (whole files: line bound,
// cut last line, every field), the python-can msgpack datagram decoder and the cannelloni
// datagram decoder. Byte 0 picks the decoder (its value mod 3); the rest is its input. Each must reject bad input with its error and never crash,
// read out of bounds, hit undefined behaviour or allocate without bound (ASan's allocation
// limit is set in the test: -rss_limit_mb / -malloc_limit_mb).
#include "transport/candump.hpp"
#include "transport/cannelloni.hpp"
#include "transport/udp_multicast.hpp"

#include <array>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t* in = data + 1;
  const std::size_t n = size - 1;
  if (data[0] % 3U == 0U) {
    std::istringstream file(std::string(reinterpret_cast<const char*>(in), n));
    cfn::transport::CandumpReader reader(file, "fuzz.log");
    try {
      while (auto r = reader.next()) {
        // A record that parsed must format back to a line that parses to the same frame.
        const std::string line = cfn::transport::format_candump_line(*r);
        const cfn::transport::LogRecord again = cfn::transport::parse_candump_line(line, "again");
        if (!(again.frame == r->frame)) std::abort();
      }
    } catch (const cfn::transport::TransportError&) {
      // rejected with a named error: fine
    }
  } else if (data[0] % 3U == 2U) {
    std::array<cfn::transport::CanFrame, 64> frames{};
    std::string why;
    const auto count = cfn::transport::unpack_cannelloni(in, n, frames.data(), frames.size(), &why);
    if (count) {
      // Decoded frames are valid and survive our own encoding (which drops what the decoder
      // ignores: the error state indicator and the flags byte's unused bits).
      std::array<std::uint8_t, 2048> bytes{};
      const auto p = cfn::transport::pack_cannelloni(frames.data(), *count, in[2], bytes.data(), bytes.size());
      std::array<cfn::transport::CanFrame, 64> back{};
      const auto again = cfn::transport::unpack_cannelloni(bytes.data(), p.bytes, back.data(), back.size());
      if (p.frames != *count || !again || *again != *count) std::abort();
      for (std::size_t i = 0; i < *count; ++i) {
        if (!(back[i] == frames[i])) std::abort();
      }
    } else if (why.empty()) {
      std::abort();
    }
  } else {
    std::string why;
    const auto frame = cfn::transport::unpack_python_can(in, n, &why);
    if (frame) {
      // Decoded frames are valid and survive our own encoding.
      const auto bytes = cfn::transport::pack_python_can(*frame);
      const auto back = cfn::transport::unpack_python_can(bytes.data(), bytes.size());
      if (!back || !(*back == *frame)) std::abort();
    } else if (why.empty()) {
      std::abort();  // every rejection names its reason
    }
  }
  return 0;
}
