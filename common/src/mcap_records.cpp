// MCAP record contents, CRC-32 and chunk compression (libzstd, liblz4 frame format).
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <memory>

#include "chorus/environment.hpp"
#include "chorus/mcap.hpp"
#include "mcap_bytes.hpp"

namespace chorus::mcap {

const unsigned char kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

Compression parse_compression(const std::string& text) {
  if (text == "zstd") return Compression::kZstd;
  if (text == "lz4") return Compression::kLz4;
  if (text == "none") return Compression::kNone;
  throw InputError("--compression '" + text + "' is not one of zstd, lz4, none");
}

const char* spec_name(Compression compression) {
  switch (compression) {
    case Compression::kZstd: return "zstd";
    case Compression::kLz4: return "lz4";
    case Compression::kNone: break;
  }
  return "";
}

Compression from_spec_name(const std::string& name) {
  if (name == "zstd") return Compression::kZstd;
  if (name == "lz4") return Compression::kLz4;
  if (name.empty()) return Compression::kNone;
  throw McapError("unsupported chunk compression '" + name + "'");
}

namespace {
/// Tables of the slicing-by-8 CRC-32: tables[0] is the classic byte table, tables[k][n] the
/// CRC of byte n followed by k zero bytes.
using CrcTables = std::array<std::array<std::uint32_t, 256>, 8>;
CrcTables make_crc_tables() {
  CrcTables t{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][n] = c;
  }
  for (std::uint32_t n = 0; n < 256; ++n)
    for (std::size_t k = 1; k < 8; ++k) t[k][n] = (t[k - 1][n] >> 8) ^ t[0][t[k - 1][n] & 0xFFu];
  return t;
}
}  // namespace

std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc) {
  static const CrcTables t = make_crc_tables();
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint32_t c = ~crc;
  for (; size >= 8; size -= 8, p += 8) {  // 8 bytes a step, byte order independent
    const std::uint32_t lo = c ^ (static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
                                  static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24);
    c = t[7][lo & 0xFFu] ^ t[6][(lo >> 8) & 0xFFu] ^ t[5][(lo >> 16) & 0xFFu] ^ t[4][lo >> 24] ^ t[3][p[4]] ^
        t[2][p[5]] ^ t[1][p[6]] ^ t[0][p[7]];
  }
  for (; size > 0; --size, ++p) c = t[0][(c ^ *p) & 0xFFu] ^ (c >> 8);
  return ~c;
}

std::size_t compress_into(Compression compression, const unsigned char* data, std::size_t size, int zstd_level,
                          std::vector<unsigned char>& buffer) {
  if (compression == Compression::kZstd) {
    // One context per thread, kept: no allocation per chunk once warm.
    thread_local std::unique_ptr<ZSTD_CCtx, std::size_t (*)(ZSTD_CCtx*)> context(ZSTD_createCCtx(), ZSTD_freeCCtx);
    if (!context) throw McapError("zstd compression failed: no context");
    if (buffer.size() < ZSTD_compressBound(size)) buffer.resize(ZSTD_compressBound(size));
    const std::size_t n = ZSTD_compressCCtx(context.get(), buffer.data(), buffer.size(), data, size, zstd_level);
    if (ZSTD_isError(n)) throw McapError(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
    return n;
  }
  if (compression == Compression::kLz4) {
    LZ4F_preferences_t prefs{};
    prefs.frameInfo.contentSize = size;
    if (buffer.size() < LZ4F_compressFrameBound(size, &prefs)) buffer.resize(LZ4F_compressFrameBound(size, &prefs));
    const std::size_t n = LZ4F_compressFrame(buffer.data(), buffer.size(), data, size, &prefs);
    if (LZ4F_isError(n)) throw McapError(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
    return n;
  }
  if (buffer.size() < size) buffer.resize(size);
  std::copy_n(data, size, buffer.begin());
  return size;
}

std::vector<unsigned char> compress(Compression compression, const unsigned char* data, std::size_t size,
                                    int zstd_level) {
  std::vector<unsigned char> out;
  out.resize(compress_into(compression, data, size, zstd_level, out));
  return out;
}

namespace {
std::vector<unsigned char> lz4_decompress(const unsigned char* data, std::size_t size, std::size_t expected) {
  std::vector<unsigned char> out(expected);
  LZ4F_dctx* ctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) throw McapError("lz4: no context");
  std::size_t produced = 0, consumed = 0, hint = 1;
  while (hint != 0 && consumed < size) {
    std::size_t dst = expected - produced, src = size - consumed;
    hint = LZ4F_decompress(ctx, out.data() + produced, &dst, data + consumed, &src, nullptr);
    if (LZ4F_isError(hint)) {
      LZ4F_freeDecompressionContext(ctx);
      throw McapError(std::string("lz4 decompression failed: ") + LZ4F_getErrorName(hint));
    }
    produced += dst;
    consumed += src;
    if (dst == 0 && src == 0) break;
  }
  LZ4F_freeDecompressionContext(ctx);
  if (hint != 0 || produced != expected)
    throw McapError("lz4 frame decompressed to " + std::to_string(produced) + " bytes, expected " +
                    std::to_string(expected));
  return out;
}
}  // namespace

std::vector<unsigned char> decompress(Compression compression, const unsigned char* data, std::size_t size,
                                      std::size_t uncompressed_size) {
  if (compression == Compression::kLz4) return lz4_decompress(data, size, uncompressed_size);
  if (compression == Compression::kNone) {
    if (size != uncompressed_size)
      throw McapError("uncompressed chunk holds " + std::to_string(size) + " bytes, expected " +
                      std::to_string(uncompressed_size));
    return std::vector<unsigned char>(data, data + size);
  }
  std::vector<unsigned char> out(uncompressed_size);
  const std::size_t n = ZSTD_decompress(out.data(), out.size(), data, size);
  if (ZSTD_isError(n)) throw McapError(std::string("zstd decompression failed: ") + ZSTD_getErrorName(n));
  if (n != uncompressed_size)
    throw McapError("zstd frame decompressed to " + std::to_string(n) + " bytes, expected " +
                    std::to_string(uncompressed_size));
  return out;
}

namespace detail {

std::vector<unsigned char> schema_content(const Schema& schema) {
  std::vector<unsigned char> c;
  Out out(c);
  out.u16(schema.id);
  out.str(schema.name);
  out.str(schema.encoding);
  out.str(schema.data);  // uint32 length-prefixed bytes
  return c;
}

std::vector<unsigned char> channel_content(const Channel& channel) {
  std::vector<unsigned char> c;
  Out out(c);
  out.u16(channel.id);
  out.u16(channel.schema_id);
  out.str(channel.topic);
  out.str(channel.message_encoding);
  out.string_map(channel.metadata);
  return c;
}

std::vector<unsigned char> chunk_index_content(const ChunkIndex& index) {
  std::vector<unsigned char> c;
  Out out(c);
  out.u64(index.message_start_time);
  out.u64(index.message_end_time);
  out.u64(index.chunk_start_offset);
  out.u64(index.chunk_length);
  out.u16_u64_map(index.message_index_offsets);
  out.u64(index.message_index_length);
  out.str(index.compression);
  out.u64(index.compressed_size);
  out.u64(index.uncompressed_size);
  return c;
}

std::vector<unsigned char> statistics_content(const Statistics& s) {
  std::vector<unsigned char> c;
  Out out(c);
  out.u64(s.message_count);
  out.u16(s.schema_count);
  out.u32(s.channel_count);
  out.u32(0);  // attachment_count
  out.u32(0);  // metadata_count
  out.u32(s.chunk_count);
  out.u64(s.message_start_time);
  out.u64(s.message_end_time);
  out.u16_u64_map(s.channel_message_counts);
  return c;
}

Schema parse_schema(In& in) {
  Schema s;
  s.id = in.u16();
  s.name = in.str();
  s.encoding = in.str();
  s.data = in.str();
  return s;
}

Channel parse_channel(In& in) {
  Channel c;
  c.id = in.u16();
  c.schema_id = in.u16();
  c.topic = in.str();
  c.message_encoding = in.str();
  c.metadata = in.string_map();
  return c;
}

ChunkIndex parse_chunk_index(In& in) {
  ChunkIndex i;
  i.message_start_time = in.u64();
  i.message_end_time = in.u64();
  i.chunk_start_offset = in.u64();
  i.chunk_length = in.u64();
  i.message_index_offsets = in.u16_u64_map();
  i.message_index_length = in.u64();
  i.compression = in.str();
  i.compressed_size = in.u64();
  i.uncompressed_size = in.u64();
  return i;
}

Statistics parse_statistics(In& in) {
  Statistics s;
  s.message_count = in.u64();
  s.schema_count = in.u16();
  s.channel_count = in.u32();
  in.u32();  // attachment_count
  in.u32();  // metadata_count
  s.chunk_count = in.u32();
  s.message_start_time = in.u64();
  s.message_end_time = in.u64();
  s.channel_message_counts = in.u16_u64_map();
  return s;
}

}  // namespace detail
}  // namespace chorus::mcap
