#include "host_sim/learn/binary_io.hpp"

#include <unistd.h>

#include <fstream>
#include <system_error>

namespace cfn::learn::detail {

uint64_t fnv1a64(const uint8_t* data, std::size_t size) {
  uint64_t h = 0xCBF29CE484222325ULL;
  for (std::size_t i = 0; i < size; ++i) {
    h ^= data[i];
    h *= 0x100000001B3ULL;
  }
  return h;
}

void ByteWriter::bytes(const void* p, std::size_t n) {
  const auto* b = static_cast<const uint8_t*>(p);
  buf_.insert(buf_.end(), b, b + n);
}
void ByteWriter::u32(uint32_t v) {
  for (int i = 0; i < 4; ++i) buf_.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void ByteWriter::u64(uint64_t v) {
  for (int i = 0; i < 8; ++i) buf_.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void ByteWriter::f32(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  u32(bits);
}

void ByteReader::bytes(void* out, std::size_t n, const char* field) {
  if (remaining() < n) throw Truncated{field};
  std::memcpy(out, p_ + pos_, n);
  pos_ += n;
}
uint8_t ByteReader::u8(const char* field) {
  uint8_t v;
  bytes(&v, 1, field);
  return v;
}
uint32_t ByteReader::u32(const char* field) {
  uint8_t b[4];
  bytes(b, 4, field);
  return static_cast<uint32_t>(b[0]) | static_cast<uint32_t>(b[1]) << 8 | static_cast<uint32_t>(b[2]) << 16 |
         static_cast<uint32_t>(b[3]) << 24;
}
uint64_t ByteReader::u64(const char* field) {
  const uint64_t lo = u32(field);
  const uint64_t hi = u32(field);
  return lo | hi << 32;
}
float ByteReader::f32(const char* field) {
  const uint32_t bits = u32(field);
  float v;
  std::memcpy(&v, &bits, 4);
  return v;
}

std::vector<uint8_t> read_whole_file(const std::filesystem::path& file, std::string* error) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    *error = "cannot open for reading";
    return {};
  }
  std::vector<uint8_t> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) *error = "read error";
  return data;
}

std::string write_file_atomically(const std::filesystem::path& file, const std::vector<uint8_t>& data) {
  std::filesystem::path tmp = file;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return "cannot create temporary file " + tmp.string();
    out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
    out.flush();
    if (!out) {
      out.close();
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      return "write to " + tmp.string() + " failed";
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    return "rename of " + tmp.string() + " failed: " + ec.message();
  }
  return "";
}

}  // namespace cfn::learn::detail
