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
  put(kMagic, 8);
  std::vector<unsigned char> header;
  Out out(header);
  out.str(options.profile);
  out.str(options.library);
  put(record(kHeader, header));
  if (options_.background) thread_ = std::thread([this] { background_loop(); });
}

Writer::~Writer() {
  try {
    close();
  } catch (const std::exception&) {
  }
  stop_background();
  if (file_) std::fclose(file_);
}

void Writer::put(const void* data, std::size_t size) {
  if (size == 0) return;
  if (std::fwrite(data, 1, size, file_) != size)
    throw McapError(path_ + ": write failed at offset " + std::to_string(file_offset_.load()) + " (" +
                    std::strerror(errno) + ")");
  file_offset_ += size;
  data_crc_ = crc32(data, size, data_crc_);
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
  std::vector<unsigned char>& chunk = open_.records;
  if (chunk.empty()) {
    open_.start_time = log_time;
    open_.end_time = log_time;
  }
  open_.start_time = std::min(open_.start_time, log_time);
  open_.end_time = std::max(open_.end_time, log_time);
  open_.message_index[channel_id].emplace_back(log_time, chunk.size());
  Out out(chunk);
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
  if (chunk.size() >= options_.chunk_size) close_chunk();
}

void Writer::close_chunk() {
  if (open_.records.empty()) return;
  if (!options_.background) {
    write_chunk(open_);
    return;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [this] { return queue_.size() < 2 || error_; });
  if (error_) std::rethrow_exception(error_);
  queue_.push_back(std::move(open_));
  open_ = ClosedChunk{};
  if (!spare_.empty()) {
    open_.records = std::move(spare_.back());
    spare_.pop_back();
  }
  changed_.notify_all();
}

void Writer::background_loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, and nothing left
    ClosedChunk chunk = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    std::exception_ptr error;
    try {
      if (!error_) write_chunk(chunk);  // after a failure the rest is dropped: the file is broken
    } catch (const std::exception&) {
      error = std::current_exception();
    }
    lock.lock();
    if (error) error_ = error;
    busy_ = false;
    spare_.push_back(std::move(chunk.records));
    changed_.notify_all();
  }
}

void Writer::drain() {
  if (!options_.background) return;
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [this] { return (queue_.empty() && !busy_) || error_; });
  if (error_) std::rethrow_exception(error_);
}

void Writer::stop_background() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void Writer::write_chunk(ClosedChunk& chunk) {
  const std::vector<unsigned char>& records = chunk.records;
  ChunkIndex index;
  index.message_start_time = chunk.start_time;
  index.message_end_time = chunk.end_time;
  index.chunk_start_offset = file_offset_;
  index.compression = spec_name(options_.compression);
  index.uncompressed_size = records.size();
  const unsigned char* body = records.data();
  std::size_t body_size = records.size();
  if (options_.compression != Compression::kNone) {
    body_size = compress_into(options_.compression, records.data(), records.size(), options_.zstd_level, compressed_);
    body = compressed_.data();
  }
  index.compressed_size = body_size;
  std::vector<unsigned char> head;  // the chunk record up to its compressed records
  Out out(head);
  out.u8(kChunk);
  out.u64(8 + 8 + 8 + 4 + 4 + index.compression.size() + 8 + body_size);
  out.u64(chunk.start_time);
  out.u64(chunk.end_time);
  out.u64(records.size());
  out.u32(crc32(records.data(), records.size()));
  out.str(index.compression);
  out.u64(body_size);
  put(head);
  put(body, body_size);
  index.chunk_length = file_offset_ - index.chunk_start_offset;
  const std::uint64_t indexes_start = file_offset_;
  for (const auto& [channel, entries] : chunk.message_index) {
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
  chunk.records.clear();
  chunk.message_index.clear();
  if (std::fflush(file_) != 0)
    throw McapError(path_ + ": write failed at offset " + std::to_string(file_offset_.load()) + " (" +
                    std::strerror(errno) + ")");
}

void Writer::flush() {
  if (closed_) return;
  close_chunk();
  drain();
  if (std::fflush(file_) != 0)
    throw McapError(path_ + ": write failed at offset " + std::to_string(file_offset_.load()) + " (" +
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
  put(kMagic, 8);
  closed_ = true;
  stop_background();
  const bool flushed = std::fflush(file_) == 0 && ::fsync(::fileno(file_)) == 0;
  const int close_result = std::fclose(file_);
  file_ = nullptr;
  if (!flushed || close_result != 0)
    throw McapError(path_ + ": cannot finish the file (" + std::strerror(errno) + ")");
}

}  // namespace chorus::mcap
