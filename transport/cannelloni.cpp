#include "transport/cannelloni.hpp"

#include <cstring>

namespace cfn::transport {
namespace {

constexpr std::uint32_t kEffFlag = 0x80000000U;  // <linux/can.h> CAN_EFF_FLAG
constexpr std::uint32_t kRtrFlag = 0x40000000U;  // CAN_RTR_FLAG
constexpr std::uint32_t kErrFlag = 0x20000000U;  // CAN_ERR_FLAG
constexpr std::uint8_t kFdLenBit = 0x80U;        // cannelloni's CANFD_FRAME mark on len
constexpr std::uint8_t kFdBrs = 0x01U;           // <linux/can.h> CANFD_BRS

void put_u32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

std::uint32_t get_u32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}

}  // namespace

std::size_t cannelloni_frame_bytes(const CanFrame& f) { return (f.fd ? 6U : 5U) + f.len; }

CannelloniPacked pack_cannelloni(const CanFrame* frames, std::size_t count, std::uint8_t seq,
                                 std::uint8_t* out, std::size_t capacity) {
  CannelloniPacked packed;
  if (capacity < kCannelloniHeaderBytes) {
    throw TransportError("cannelloni datagram: " + std::to_string(capacity) + " bytes hold no header");
  }
  std::size_t at = kCannelloniHeaderBytes;
  // The count field is 16 bits; a datagram of 1472 bytes holds at most 293 frames anyway.
  while (packed.frames < count && packed.frames < 0xFFFFU) {
    const CanFrame& f = frames[packed.frames];
    const std::size_t need = cannelloni_frame_bytes(f);
    if (need > capacity - at) break;
    put_u32(out + at, (f.extended ? kEffFlag : 0U) | f.id);
    at += 4;
    if (f.fd) {
      out[at++] = static_cast<std::uint8_t>(f.len | kFdLenBit);
      out[at++] = f.brs ? kFdBrs : 0U;
    } else {
      out[at++] = f.len;
    }
    std::memcpy(out + at, f.data.data(), f.len);
    at += f.len;
    ++packed.frames;
  }
  if (packed.frames == 0 && count > 0) {
    throw TransportError("cannelloni datagram: a frame of " + std::to_string(cannelloni_frame_bytes(frames[0])) +
                         " bytes does not fit in " + std::to_string(capacity) + " bytes");
  }
  out[0] = kCannelloniVersion;
  out[1] = kCannelloniOpData;
  out[2] = seq;
  out[3] = static_cast<std::uint8_t>(packed.frames >> 8);
  out[4] = static_cast<std::uint8_t>(packed.frames);
  packed.bytes = at;
  return packed;
}

std::optional<std::size_t> unpack_cannelloni(const std::uint8_t* data, std::size_t size, CanFrame* out,
                                             std::size_t capacity, std::string* why) {
  auto reject = [why](const std::string& reason) -> std::optional<std::size_t> {
    if (why) *why = "cannelloni datagram: " + reason;
    return std::nullopt;
  };
  if (size < kCannelloniHeaderBytes) return reject(std::to_string(size) + " bytes, shorter than its 5-byte header");
  if (data[0] != kCannelloniVersion) return reject("version " + std::to_string(data[0]) + " (expected 2)");
  if (data[1] != kCannelloniOpData) return reject("op code " + std::to_string(data[1]) + " is not DATA (0)");
  const std::size_t count = (std::size_t{data[3]} << 8) | data[4];
  if (count == 0) return reject("it announces no frames");
  if (count > capacity) {
    return reject("it announces " + std::to_string(count) + " frames, more than the " + std::to_string(capacity) +
                  " one datagram is read into");
  }
  std::size_t at = kCannelloniHeaderBytes;
  for (std::size_t i = 0; i < count; ++i) {
    const std::string which = "frame " + std::to_string(i + 1) + " of " + std::to_string(count);
    if (size - at < 5) return reject(which + " is cut short (its identifier and length are missing)");
    const std::uint32_t raw_id = get_u32(data + at);
    const std::uint8_t len_byte = data[at + 4];
    at += 5;
    if (raw_id & (kRtrFlag | kErrFlag)) {
      return reject(which + " is a " + std::string((raw_id & kErrFlag) ? "error" : "remote") +
                    " frame; only data frames are carried");
    }
    CanFrame f;
    f.extended = (raw_id & kEffFlag) != 0;
    f.id = raw_id & ~kEffFlag;
    f.fd = (len_byte & kFdLenBit) != 0;
    f.len = static_cast<std::uint8_t>(len_byte & ~kFdLenBit);
    if (f.fd) {
      if (size - at < 1) return reject(which + " is cut short (its CAN FD flags byte is missing)");
      f.brs = (data[at] & kFdBrs) != 0;
      ++at;
    } else {
      f.brs = false;
    }
    try {
      validate_frame(f, which);
    } catch (const TransportError& e) {
      return reject(e.what());
    }
    if (size - at < f.len) {
      return reject(which + " is cut short (" + std::to_string(size - at) + " of its " + std::to_string(f.len) +
                    " data bytes)");
    }
    std::memcpy(f.data.data(), data + at, f.len);
    at += f.len;
    out[i] = f;
  }
  if (at != size) return reject(std::to_string(size - at) + " bytes after its last frame");
  return count;
}

}  // namespace cfn::transport
