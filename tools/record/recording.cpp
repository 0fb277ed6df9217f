#include "recording.hpp"

#include <algorithm>
#include <ctime>
#include <filesystem>

namespace chorus::record {

namespace {

std::string utc_stamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y%m%dT%H%M%SZ", &tm);
  return text;
}

}  // namespace

RecordingSink::RecordingSink(SinkOptions options, std::vector<TopicSpec> topics)
    : options_(std::move(options)), topics_(std::move(topics)), stem_("chorus-" + utc_stamp()), latched_(topics_.size()),
      topic_messages_(topics_.size(), 0) {
  open_next();
}

void RecordingSink::open_next() {
  if (writer_) {
    writer_->close();
    closed_bytes_ += writer_->bytes_written();
    closed_uncompressed_ += writer_->uncompressed_chunk_bytes();
    closed_compressed_ += writer_->compressed_chunk_bytes();
  }
  char index[16];
  std::snprintf(index, sizeof index, "-%03zu.mcap", files_.size());
  const std::string path = (std::filesystem::path(options_.dir) / (stem_ + index)).string();
  if (std::filesystem::exists(path)) throw mcap::McapError(path + ": exists already (not overwritten)");
  writer_ = std::make_unique<mcap::Writer>(path, options_.writer);
  files_.push_back(path);
  file_start_ = std::chrono::steady_clock::now();
  channels_.clear();
  for (const TopicSpec& topic : topics_) {
    const std::uint16_t schema = writer_->add_schema(topic.type_name, "omgidl", wire_idl_text());
    channels_.push_back(writer_->add_channel(schema, topic.name, "cdr"));
  }
  for (std::size_t t = 0; t < topics_.size(); ++t)
    if (latched_[t].set) writer_->write(channels_[t], latched_[t].log_time, latched_[t].publish_time,
                                        latched_[t].payload.data(), latched_[t].payload.size());
}

bool RecordingSink::split_due() const {
  // The open chunk counts at the compression ratio seen so far (its size on disk once closed).
  const double ratio = compressed_bytes() > 0 ? static_cast<double>(compressed_bytes()) /
                                                    static_cast<double>(std::max<std::uint64_t>(uncompressed_bytes(), 1))
                                              : 1.0;
  const auto size = static_cast<std::uint64_t>(static_cast<double>(writer_->bytes_written()) +
                                               ratio * static_cast<double>(writer_->open_chunk_bytes()));
  if (options_.split_bytes > 0 && size >= options_.split_bytes) return true;
  if (options_.split_seconds <= 0) return false;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - file_start_).count() >= options_.split_seconds;
}

void RecordingSink::write(std::size_t topic, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                          const std::vector<unsigned char>& payload) {
  if (split_due()) open_next();
  writer_->write(channels_.at(topic), log_time_ns, publish_time_ns, payload.data(), payload.size());
  ++messages_;
  ++topic_messages_[topic];
  if (topics_[topic].latched) latched_[topic] = {true, log_time_ns, publish_time_ns, payload};
}

void RecordingSink::flush() { writer_->flush(); }

void RecordingSink::close() { writer_->close(); }

std::uint64_t RecordingSink::bytes() const { return closed_bytes_ + writer_->bytes_written(); }
std::uint64_t RecordingSink::uncompressed_bytes() const {
  return closed_uncompressed_ + writer_->uncompressed_chunk_bytes();
}
double RecordingSink::compression_ratio() const {
  const std::uint64_t compressed = compressed_bytes();
  return compressed ? static_cast<double>(uncompressed_bytes()) / static_cast<double>(compressed) : 0.0;
}
std::uint64_t RecordingSink::compressed_bytes() const { return closed_compressed_ + writer_->compressed_chunk_bytes(); }

bool StreamTracker::follows(std::uint64_t actor_id, std::uint32_t epoch) {
  if (!following_) {
    following_ = true;
    actor_id_ = actor_id;
    epoch_ = epoch;
  }
  return actor_id == actor_id_ && epoch == epoch_;
}

void StreamTracker::on_batch(const BatchHeader& batch) {
  if (!follows(batch.actor_id, batch.epoch)) return;
  if (steps_ > 0 && batch.first_seq > next_seq_) {
    ++gaps_;
    steps_missed_ += batch.first_seq - next_seq_;
  }
  if (steps_ == 0 || batch.first_seq + batch.steps > next_seq_) {
    steps_ += batch.steps;
    next_seq_ = batch.first_seq + batch.steps;
  }
}

void StreamTracker::on_end(const EndOfStreamFields& end) {
  if (follows(end.actor_id, end.epoch)) end_ = end;
}

}  // namespace chorus::record
