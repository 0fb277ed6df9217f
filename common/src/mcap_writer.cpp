// MCAP writer (see chorus/mcap.hpp).
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "chorus/mcap.hpp"
#include "mcap_bytes.hpp"

namespace chorus::mcap {

using detail::Out;

namespace {
std::vector<unsigned char> record(std::uint8_t opcode, const std::vector<unsigned char>& content) {
  std::vector<unsigned char> r;
  r.reserve(content.size() + 9);
  Out(r).record(opcode, content);
  return r;
}
}  // namespace

Writer::Writer(const std::string& path, const WriterOptions& options) : path_(path), options_(options) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw McapError(path + ": cannot create (" + std::strerror(errno) + ")");
  put(std::vector<unsigned char>(kMagic, kMagic + 8));
  std::vector<unsigned char> header;
  Out out(header);
  out.str(options.profile);
  out.str(options.library);
  put(record(kHeader, header));
}

Writer::~Writer() {
  try {
    close();
  } catch (const std::exception&) {
  }
  if (file_) std::fclose(file_);
}

void Writer::put(const std::vector<unsigned char>& bytes) {
  if (bytes.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    throw McapError(path_ + ": write failed at offset " + std::to_string(file_offset_) + " (" +
                    std::strerror(errno) + ")");
  file_offset_ += bytes.size();
  data_crc_ = crc32(bytes.data(), bytes.size(), data_crc_);
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  flush();
  Schema schema{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  put(record(kSchema, detail::schema_content(schema)));
  schemas_.push_back(schema);
  return schema.id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  flush();
  Channel channel{static_cast<std::uint16_t>(channels_.size()), schema_id, topic, message_encoding, metadata};
  put(record(kChannel, detail::channel_content(channel)));
  channels_.push_back(channel);
  next_sequence_.push_back(0);
  return channel.id;
}

void Writer::write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time, const void* data,
                   std::size_t size) {
  if (closed_) throw McapError(path_ + ": write after close");
  if (channel_id >= channels_.size()) throw McapError(path_ + ": unknown channel " + std::to_string(channel_id));
  if (chunk_.empty()) {
    chunk_start_time_ = log_time;
    chunk_end_time_ = log_time;
  }
  chunk_start_time_ = std::min(chunk_start_time_, log_time);
  chunk_end_time_ = std::max(chunk_end_time_, log_time);
  chunk_message_index_[channel_id].emplace_back(log_time, chunk_.size());
  Out out(chunk_);
  out.u8(kMessage);
  out.u64(2 + 4 + 8 + 8 + size);
  out.u16(channel_id);
  out.u32(next_sequence_[channel_id]++);
  out.u64(log_time);
  out.u64(publish_time);
  out.raw(data, size);
  if (statistics_.message_count == 0 || log_time < statistics_.message_start_time)
    statistics_.message_start_time = log_time;
  statistics_.message_end_time = std::max(statistics_.message_end_time, log_time);
  ++statistics_.message_count;
  ++statistics_.channel_message_counts[channel_id];
  if (chunk_.size() >= options_.chunk_size) flush();
}

void Writer::write_chunk() {
  ChunkIndex index;
  index.message_start_time = chunk_start_time_;
  index.message_end_time = chunk_end_time_;
  index.chunk_start_offset = file_offset_;
  index.compression = spec_name(options_.compression);
  index.uncompressed_size = chunk_.size();
  const std::vector<unsigned char> compressed =
      compress(options_.compression, chunk_.data(), chunk_.size(), options_.zstd_level);
  index.compressed_size = compressed.size();
  std::vector<unsigned char> content;
  content.reserve(compressed.size() + 64);
  Out out(content);
  out.u64(chunk_start_time_);
  out.u64(chunk_end_time_);
  out.u64(chunk_.size());
  out.u32(crc32(chunk_.data(), chunk_.size()));
  out.str(index.compression);
  out.u64(compressed.size());
  out.raw(compressed.data(), compressed.size());
  put(record(kChunk, content));
  index.chunk_length = file_offset_ - index.chunk_start_offset;
  const std::uint64_t indexes_start = file_offset_;
  for (const auto& [channel, entries] : chunk_message_index_) {
    std::vector<unsigned char> mi;
    Out m(mi);
    m.u16(channel);
    m.u32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, offset] : entries) {
      m.u64(time);
      m.u64(offset);
    }
    index.message_index_offsets[channel] = file_offset_;
    put(record(kMessageIndex, mi));
  }
  index.message_index_length = file_offset_ - indexes_start;
  uncompressed_total_ += index.uncompressed_size;
  compressed_total_ += index.compressed_size;
  chunk_indexes_.push_back(index);
  ++statistics_.chunk_count;
  chunk_.clear();
  chunk_message_index_.clear();
}

void Writer::flush() {
  if (closed_) return;
  if (!chunk_.empty()) write_chunk();
  if (std::fflush(file_) != 0)
    throw McapError(path_ + ": write failed at offset " + std::to_string(file_offset_) + " (" +
                    std::strerror(errno) + ")");
}

void Writer::write_summary() {
  const std::uint64_t summary_start = file_offset_;
  std::uint32_t summary_crc = 0;
  std::vector<unsigned char> summary;
  std::vector<unsigned char> offsets;
  auto group = [&](std::uint8_t opcode, const std::vector<std::vector<unsigned char>>& contents) {
    if (contents.empty()) return;
    const std::uint64_t start = summary_start + summary.size();
    for (const auto& c : contents) Out(summary).record(opcode, c);
    std::vector<unsigned char> so;
    Out o(so);
    o.u8(opcode);
    o.u64(start);
    o.u64(summary_start + summary.size() - start);
    Out(offsets).record(kSummaryOffset, so);
  };
  std::vector<std::vector<unsigned char>> contents;
  for (const auto& s : schemas_) contents.push_back(detail::schema_content(s));
  group(kSchema, contents);
  contents.clear();
  for (const auto& c : channels_) contents.push_back(detail::channel_content(c));
  group(kChannel, contents);
  statistics_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  statistics_.channel_count = static_cast<std::uint32_t>(channels_.size());
  group(kStatistics, {detail::statistics_content(statistics_)});
  contents.clear();
  for (const auto& i : chunk_indexes_) contents.push_back(detail::chunk_index_content(i));
  group(kChunkIndex, contents);
  const std::uint64_t offsets_start = summary_start + summary.size();
  std::vector<unsigned char> footer;
  Out f(footer);
  f.u8(kFooter);
  f.u64(8 + 8 + 4);
  f.u64(summary_start);
  f.u64(offsets_start);
  summary_crc = crc32(summary.data(), summary.size());
  summary_crc = crc32(offsets.data(), offsets.size(), summary_crc);
  summary_crc = crc32(footer.data(), footer.size(), summary_crc);
  f.u32(summary_crc);
  put(summary);
  put(offsets);
  put(footer);
}

void Writer::close() {
  if (closed_ || !file_) return;
  flush();
  std::vector<unsigned char> data_end;
  Out(data_end).u32(data_crc_);
  put(record(kDataEnd, data_end));
  write_summary();
  put(std::vector<unsigned char>(kMagic, kMagic + 8));
  closed_ = true;
  const bool flushed = std::fflush(file_) == 0 && ::fsync(::fileno(file_)) == 0;
  const int close_result = std::fclose(file_);
  file_ = nullptr;
  if (!flushed || close_result != 0)
    throw McapError(path_ + ": cannot finish the file (" + std::strerror(errno) + ")");
}

}  // namespace chorus::mcap
