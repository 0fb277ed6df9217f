// MCAP reader (see chorus/mcap.hpp).
#include <cerrno>
#include <cstring>
#include <memory>

#include "chorus/mcap.hpp"
#include "mcap_bytes.hpp"

namespace chorus::mcap {

using detail::In;

namespace {

constexpr std::uint64_t kFooterRecordSize = 1 + 8 + 8 + 8 + 4;

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

File open_file(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) throw McapError(path + ": cannot open (" + std::strerror(errno) + ")");
  return f;
}

std::uint64_t file_size(std::FILE* f) {
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  return size < 0 ? 0 : static_cast<std::uint64_t>(size);
}

/// Reads `n` bytes at the current position; false when the file ends first.
bool read_exact(std::FILE* f, std::vector<unsigned char>& out, std::uint64_t n) {
  out.resize(static_cast<std::size_t>(n));
  return n == 0 || std::fread(out.data(), 1, out.size(), f) == out.size();
}

std::string at(const std::string& path, std::uint64_t offset) { return path + ": offset " + std::to_string(offset); }

/// The channels a reader has seen so far, by id.
using ChannelMap = std::map<std::uint16_t, Channel>;

/// What deliver_chunk() reuses from one chunk to the next: the decompressed records and the
/// messages found in them (nothing allocated per chunk once warm).
struct ChunkScratch {
  std::vector<unsigned char> plain;
  std::vector<MessageView> messages;
};

/// Verifies and decompresses the chunk record whose content is `content` (record at `offset`),
/// then calls `on_message` for each message in it. Throws McapError naming file and offset.
std::uint64_t deliver_chunk(const std::vector<unsigned char>& content, const std::string& path, std::uint64_t offset,
                            ChannelMap& channels, std::vector<Schema>* schemas, const MessageCallback& on_message,
                            ChunkScratch& scratch) {
  const std::string where = at(path, offset) + " (chunk)";
  In in(content.data(), content.size(), where);
  in.u64();  // message_start_time
  in.u64();  // message_end_time
  const std::uint64_t uncompressed_size = in.u64();
  const std::uint32_t expected_crc = in.u32();
  const std::string compression = in.str();
  const std::uint64_t records_size = in.u64();
  const unsigned char* records = in.take(records_size);
  const unsigned char* plain = nullptr;
  try {
    plain = decompress_into(from_spec_name(compression), records, records_size, uncompressed_size, scratch.plain);
  } catch (const McapError& e) {
    throw McapError("corrupt chunk at " + where + ": " + e.what());
  }
  const std::uint32_t crc = crc32(plain, uncompressed_size);
  if (expected_crc != 0 && crc != expected_crc)
    throw McapError("corrupt chunk at " + where + ": CRC mismatch (stored " + std::to_string(expected_crc) +
                    ", computed " + std::to_string(crc) + ")");
  In body(plain, uncompressed_size, where);
  std::vector<MessageView>& messages = scratch.messages;
  messages.clear();
  while (!body.empty()) {
    const std::uint8_t opcode = body.u8();
    const std::uint64_t length = body.u64();
    In rec(body.take(length), static_cast<std::size_t>(length), where);
    if (opcode == kMessage) {
      MessageView m;
      m.channel_id = rec.u16();
      m.sequence = rec.u32();
      m.log_time = rec.u64();
      m.publish_time = rec.u64();
      m.size = rec.left();
      m.data = rec.take(m.size);
      m.chunk_offset = offset;
      if (!channels.count(m.channel_id))
        throw McapError("corrupt chunk at " + where + ": message on unknown channel " + std::to_string(m.channel_id));
      messages.push_back(m);
    } else if (opcode == kChannel) {
      Channel c = detail::parse_channel(rec);
      channels[c.id] = c;
    } else if (opcode == kSchema && schemas) {
      schemas->push_back(detail::parse_schema(rec));
    }
  }
  // Everything in the chunk checked first: nothing of a corrupt chunk is delivered.
  for (const MessageView& m : messages) on_message(channels.at(m.channel_id), m);
  return messages.size();
}

struct Footer {
  std::uint64_t summary_start = 0;
  std::uint64_t summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
};

/// Reads and checks the footer and trailing magic at the end of a file of `size` bytes.
Footer read_footer(std::FILE* f, const std::string& path, std::uint64_t size) {
  if (size < 8 + kFooterRecordSize + 8) throw McapError(path + ": too short for an MCAP footer");
  std::vector<unsigned char> tail;
  std::fseek(f, static_cast<long>(size - kFooterRecordSize - 8), SEEK_SET);
  if (!read_exact(f, tail, kFooterRecordSize + 8)) throw McapError(path + ": cannot read the footer");
  if (std::memcmp(tail.data() + kFooterRecordSize, kMagic, 8) != 0) throw McapError(path + ": no trailing magic");
  In in(tail.data(), tail.size(), at(path, size - kFooterRecordSize - 8) + " (footer)");
  if (in.u8() != kFooter || in.u64() != 20) throw McapError(at(path, size - kFooterRecordSize - 8) + ": no footer");
  Footer footer;
  footer.summary_start = in.u64();
  footer.summary_offset_start = in.u64();
  footer.summary_crc = in.u32();
  return footer;
}

}  // namespace

Summary read_summary(const std::string& path) {
  File f = open_file(path);
  const std::uint64_t size = file_size(f.get());
  const Footer footer = read_footer(f.get(), path, size);
  const std::uint64_t footer_start = size - kFooterRecordSize - 8;
  if (footer.summary_start == 0 || footer.summary_start > footer_start)
    throw McapError(path + ": no summary section");
  std::vector<unsigned char> bytes;
  std::fseek(f.get(), static_cast<long>(footer.summary_start), SEEK_SET);
  if (!read_exact(f.get(), bytes, footer_start + 1 + 8 + 16 - footer.summary_start))
    throw McapError(path + ": cannot read the summary");
  const std::uint32_t crc = crc32(bytes.data(), bytes.size());
  if (footer.summary_crc != 0 && crc != footer.summary_crc)
    throw McapError(at(path, footer.summary_start) + ": summary CRC mismatch (stored " +
                    std::to_string(footer.summary_crc) + ", computed " + std::to_string(crc) + ")");
  Summary summary;
  In in(bytes.data(), static_cast<std::size_t>(footer_start - footer.summary_start), at(path, footer.summary_start));
  while (!in.empty()) {
    const std::uint8_t opcode = in.u8();
    const std::uint64_t length = in.u64();
    In rec(in.take(length), static_cast<std::size_t>(length), at(path, footer.summary_start) + " (summary)");
    if (opcode == kSchema) summary.schemas.push_back(detail::parse_schema(rec));
    if (opcode == kChannel) summary.channels.push_back(detail::parse_channel(rec));
    if (opcode == kStatistics) summary.statistics = detail::parse_statistics(rec);
    if (opcode == kChunkIndex) summary.chunk_indexes.push_back(detail::parse_chunk_index(rec));
    if (opcode == kSummaryOffset) {
      const std::uint8_t group = rec.u8();
      const std::uint64_t start = rec.u64();
      summary.summary_offsets[group] = {start, rec.u64()};
    }
  }
  return summary;
}

void read_chunk(const std::string& path, const Summary& summary, const ChunkIndex& index,
                const MessageCallback& on_message) {
  File f = open_file(path);
  std::vector<unsigned char> record;
  std::fseek(f.get(), static_cast<long>(index.chunk_start_offset), SEEK_SET);
  if (index.chunk_length < 9 || !read_exact(f.get(), record, index.chunk_length) || record[0] != kChunk)
    throw McapError(at(path, index.chunk_start_offset) + ": no chunk record there");
  ChannelMap channels;
  for (const Channel& c : summary.channels) channels[c.id] = c;
  const std::vector<unsigned char> content(record.begin() + 9, record.end());
  ChunkScratch scratch;
  deliver_chunk(content, path, index.chunk_start_offset, channels, nullptr, on_message, scratch);
}

namespace {

/// Compares the summary of a complete file with what the linear read found.
void check_summary(const std::string& path, const ReadResult& result, const std::vector<std::uint64_t>& chunk_offsets) {
  const Summary summary = read_summary(path);
  if (summary.chunk_indexes.size() != chunk_offsets.size())
    throw McapError(path + ": summary lists " + std::to_string(summary.chunk_indexes.size()) + " chunks, the file has " +
                    std::to_string(chunk_offsets.size()));
  for (std::size_t i = 0; i < chunk_offsets.size(); ++i)
    if (summary.chunk_indexes[i].chunk_start_offset != chunk_offsets[i])
      throw McapError(at(path, chunk_offsets[i]) + ": chunk index " + std::to_string(i) + " points to offset " +
                      std::to_string(summary.chunk_indexes[i].chunk_start_offset));
  if (summary.statistics.message_count != result.messages ||
      summary.statistics.channel_message_counts != result.messages_per_channel)
    throw McapError(path + ": statistics count " + std::to_string(summary.statistics.message_count) +
                    " messages, the chunks hold " + std::to_string(result.messages));
}

void mark_truncated(ReadResult& result, const std::string& path, std::uint64_t offset, const char* inside) {
  result.truncated = true;
  result.truncation = path + ": truncated at offset " + std::to_string(offset) + " (inside " + inside +
                      "); read up to offset " + std::to_string(result.valid_bytes) + ", " +
                      std::to_string(result.chunks) + " complete chunks, " + std::to_string(result.messages) +
                      " messages";
}

}  // namespace

ReadResult read_file(const std::string& path, const MessageCallback& on_message, const std::function<bool()>& done) {
  File f = open_file(path);
  const std::uint64_t size = file_size(f.get());
  ReadResult result;
  std::vector<unsigned char> bytes;
  if (!read_exact(f.get(), bytes, 8) || std::memcmp(bytes.data(), kMagic, 8) != 0)
    throw McapError(path + ": not an MCAP file (no magic at offset 0)");
  std::uint32_t data_crc = crc32(bytes.data(), 8);
  std::uint64_t offset = 8;
  result.valid_bytes = offset;
  ChannelMap channels;
  std::vector<std::uint64_t> chunk_offsets;
  std::vector<unsigned char> head;
  ChunkScratch scratch;
  while (true) {
    if (!read_exact(f.get(), head, 9)) {
      mark_truncated(result, path, offset, "a record header");
      break;
    }
    const std::uint8_t opcode = head[0];
    std::uint64_t length = 0;
    for (int i = 0; i < 8; ++i) length |= static_cast<std::uint64_t>(head[1 + i]) << (8 * i);
    if (length > size - offset - 9 || !read_exact(f.get(), bytes, length)) {
      mark_truncated(result, path, offset, opcode == kChunk ? "a chunk" : "a record");
      break;
    }
    In rec(bytes.data(), bytes.size(), at(path, offset));
    if (opcode == kDataEnd) {
      const std::uint32_t stored = rec.u32();
      if (stored != 0 && stored != data_crc)
        throw McapError(at(path, offset) + ": data section CRC mismatch (stored " + std::to_string(stored) +
                        ", computed " + std::to_string(data_crc) + ")");
      break;
    }
    if (opcode == kSchema) result.schemas.push_back(detail::parse_schema(rec));
    if (opcode == kChannel) {
      Channel c = detail::parse_channel(rec);
      channels[c.id] = c;
      result.channels.push_back(c);
    }
    if (opcode == kChunk) {
      const MessageCallback count = [&](const Channel& channel, const MessageView& m) {
        ++result.messages_per_channel[channel.id];
        on_message(channel, m);
      };
      result.messages += deliver_chunk(bytes, path, offset, channels, &result.schemas, count, scratch);
      ++result.chunks;
      chunk_offsets.push_back(offset);
    }
    data_crc = crc32(head.data(), head.size(), data_crc);
    data_crc = crc32(bytes.data(), bytes.size(), data_crc);
    offset += 9 + length;
    result.valid_bytes = offset;
    if (opcode == kChunk && done && done()) return result;
  }
  if (!result.truncated) {
    check_summary(path, result, chunk_offsets);
    result.complete = true;
  }
  return result;
}

}  // namespace chorus::mcap
