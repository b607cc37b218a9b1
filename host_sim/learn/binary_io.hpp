// Little-endian binary writing/reading with an FNV-1a-64 checksum and atomic file replacement,
// shared by model and dataset files. Internal to cfn_learn.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace cfn::learn::detail {

uint64_t fnv1a64(const uint8_t* data, std::size_t size);

class ByteWriter {
 public:
  void bytes(const void* p, std::size_t n);
  void u8(uint8_t v) { bytes(&v, 1); }
  void u32(uint32_t v);
  void i32(int32_t v) { u32(static_cast<uint32_t>(v)); }
  void u64(uint64_t v);
  void f32(float v);
  const std::vector<uint8_t>& data() const { return buf_; }
  // Appends the FNV-1a-64 of everything written so far.
  void checksum() { u64(fnv1a64(buf_.data(), buf_.size())); }

 private:
  std::vector<uint8_t> buf_;
};

// Thrown by ByteReader when the data ends early; callers turn it into their file error.
struct Truncated {
  std::string field;
};

class ByteReader {
 public:
  ByteReader(const uint8_t* data, std::size_t size) : p_(data), size_(size) {}
  void bytes(void* out, std::size_t n, const char* field);
  uint8_t u8(const char* field);
  uint32_t u32(const char* field);
  int32_t i32(const char* field) { return static_cast<int32_t>(u32(field)); }
  uint64_t u64(const char* field);
  float f32(const char* field);
  std::size_t offset() const { return pos_; }
  std::size_t remaining() const { return size_ - pos_; }

 private:
  const uint8_t* p_;
  std::size_t size_, pos_ = 0;
};

std::vector<uint8_t> read_whole_file(const std::filesystem::path& file, std::string* error);
// Writes to "<file>.tmp.<pid>" and renames it over file; returns "" or the reason it failed.
std::string write_file_atomically(const std::filesystem::path& file, const std::vector<uint8_t>& data);

}  // namespace cfn::learn::detail
