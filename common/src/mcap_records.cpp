// MCAP record contents, CRC-32 (libdeflate) and chunk compression (libzstd, liblz4 frame format).
#include <libdeflate.h>
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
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

std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc) {
  // libdeflate's CRC-32 (carry-less multiplication where the CPU has it): about 5 times the
  // slicing-by-8 table version this replaced (docs/recording.md, "Replay").
  return libdeflate_crc32(crc, data, size);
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
void lz4_decompress(const unsigned char* data, std::size_t size, std::size_t expected, unsigned char* out) {
  // One decompression context per thread, kept (reset after a failed frame).
  thread_local const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> context = [] {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) ctx = nullptr;
    return std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)>(ctx, &LZ4F_freeDecompressionContext);
  }();
  if (!context) throw McapError("lz4: no context");
  LZ4F_resetDecompressionContext(context.get());
  std::size_t produced = 0, consumed = 0, hint = 1;
  while (hint != 0 && consumed < size) {
    std::size_t dst = expected - produced, src = size - consumed;
    hint = LZ4F_decompress(context.get(), out + produced, &dst, data + consumed, &src, nullptr);
    if (LZ4F_isError(hint)) throw McapError(std::string("lz4 decompression failed: ") + LZ4F_getErrorName(hint));
    produced += dst;
    consumed += src;
    if (dst == 0 && src == 0) break;
  }
  if (hint != 0 || produced != expected)
    throw McapError("lz4 frame decompressed to " + std::to_string(produced) + " bytes, expected " +
                    std::to_string(expected));
}

void zstd_decompress(const unsigned char* data, std::size_t size, std::size_t expected, unsigned char* out) {
  thread_local const std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> context(ZSTD_createDCtx(), &ZSTD_freeDCtx);
  if (!context) throw McapError("zstd decompression failed: no context");
  const std::size_t n = ZSTD_decompressDCtx(context.get(), out, expected, data, size);
  if (ZSTD_isError(n)) throw McapError(std::string("zstd decompression failed: ") + ZSTD_getErrorName(n));
  if (n != expected)
    throw McapError("zstd frame decompressed to " + std::to_string(n) + " bytes, expected " + std::to_string(expected));
}
}  // namespace

const unsigned char* decompress_into(Compression compression, const unsigned char* data, std::size_t size,
                                     std::size_t uncompressed_size, std::vector<unsigned char>& buffer) {
  if (compression == Compression::kNone) {
    if (size != uncompressed_size)
      throw McapError("uncompressed chunk holds " + std::to_string(size) + " bytes, expected " +
                      std::to_string(uncompressed_size));
    return data;
  }
  if (buffer.size() < uncompressed_size) buffer.resize(uncompressed_size);
  if (compression == Compression::kLz4) lz4_decompress(data, size, uncompressed_size, buffer.data());
  else zstd_decompress(data, size, uncompressed_size, buffer.data());
  return buffer.data();
}

std::vector<unsigned char> decompress(Compression compression, const unsigned char* data, std::size_t size,
                                      std::size_t uncompressed_size) {
  std::vector<unsigned char> out;
  const unsigned char* plain = decompress_into(compression, data, size, uncompressed_size, out);
  if (plain != out.data()) out.assign(plain, plain + uncompressed_size);
  out.resize(uncompressed_size);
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
