#pragma once
// Little-endian encoding of MCAP record fields (private to the MCAP writer and reader).
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "chorus/mcap.hpp"

namespace chorus::mcap::detail {

/// Appends record fields to a byte buffer.
class Out {
 public:
  explicit Out(std::vector<unsigned char>& bytes) : bytes_(bytes) {}
  void u8(std::uint8_t v) { bytes_.push_back(v); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void raw(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    bytes_.insert(bytes_.end(), p, p + size);
  }
  void str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  void string_map(const std::map<std::string, std::string>& m) {
    std::vector<unsigned char> body;
    Out out(body);
    for (const auto& [k, v] : m) {
      out.str(k);
      out.str(v);
    }
    u32(static_cast<std::uint32_t>(body.size()));
    raw(body.data(), body.size());
  }
  void u16_u64_map(const std::map<std::uint16_t, std::uint64_t>& m) {
    u32(static_cast<std::uint32_t>(m.size() * 10));
    for (const auto& [k, v] : m) {
      u16(k);
      u64(v);
    }
  }
  /// Opcode and content length of a record whose content is `content`, then the content.
  void record(std::uint8_t opcode, const std::vector<unsigned char>& content) {
    u8(opcode);
    u64(content.size());
    raw(content.data(), content.size());
  }

 private:
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(static_cast<unsigned char>(v >> (8 * i)));
  }
  std::vector<unsigned char>& bytes_;
};

/// Reads record fields from a byte range; throws McapError(`where` + ": ...") past its end.
class In {
 public:
  In(const unsigned char* data, std::size_t size, std::string where) : p_(data), end_(data + size), where_(std::move(where)) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  const unsigned char* take(std::uint64_t n) {
    need(n);
    const unsigned char* at = p_;
    p_ += n;
    return at;
  }
  std::string str() {
    const std::uint32_t n = u32();
    const unsigned char* at = take(n);
    return std::string(reinterpret_cast<const char*>(at), n);
  }
  std::map<std::string, std::string> string_map() {
    const std::uint32_t n = u32();
    In body(take(n), n, where_);
    std::map<std::string, std::string> m;
    while (!body.empty()) {
      std::string k = body.str();
      m[k] = body.str();
    }
    return m;
  }
  std::map<std::uint16_t, std::uint64_t> u16_u64_map() {
    const std::uint32_t n = u32();
    In body(take(n), n, where_);
    std::map<std::uint16_t, std::uint64_t> m;
    while (!body.empty()) {
      const std::uint16_t k = body.u16();
      m[k] = body.u64();
    }
    return m;
  }
  bool empty() const { return p_ == end_; }
  std::size_t left() const { return static_cast<std::size_t>(end_ - p_); }
  const unsigned char* here() const { return p_; }

 private:
  void need(std::uint64_t n) const {
    if (n > left()) throw McapError(where_ + ": record field runs past the end of its record");
  }
  std::uint64_t le(int n) {
    need(static_cast<std::uint64_t>(n));
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(p_[i]) << (8 * i);
    p_ += n;
    return v;
  }
  const unsigned char* p_;
  const unsigned char* end_;
  std::string where_;
};

/// Content of a schema record.
std::vector<unsigned char> schema_content(const Schema& schema);
/// Content of a channel record.
std::vector<unsigned char> channel_content(const Channel& channel);
/// Content of a chunk index record.
std::vector<unsigned char> chunk_index_content(const ChunkIndex& index);
/// Content of a statistics record.
std::vector<unsigned char> statistics_content(const Statistics& statistics);
/// Parses a schema record's content.
Schema parse_schema(In& in);
/// Parses a channel record's content.
Channel parse_channel(In& in);
/// Parses a chunk index record's content.
ChunkIndex parse_chunk_index(In& in);
/// Parses a statistics record's content.
Statistics parse_statistics(In& in);

}  // namespace chorus::mcap::detail
