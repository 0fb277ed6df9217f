#pragma once
// The DDS-free half of chorus-record: the recording's files (MCAP, split by size or time,
// one channel per chorus topic) and what the recorder learns from the CDR bytes it stores.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "chorus/dds/cdr_peek.hpp"
#include "chorus/mcap.hpp"

namespace chorus::record {

/// The IDL text of the wire contract (idl/chorus.idl, embedded at build time).
const std::string& wire_idl_text();

/// A recorded topic: its name and the IDL type of its samples.
struct TopicSpec {
  std::string name;
  std::string type_name;
  bool latched = false;  ///< its last sample is written again at the start of every split file
};

using dds::BatchHeader;  // the CDR peeks of common/dds (chorus/dds/cdr_peek.hpp)
using dds::EndOfStreamFields;
using dds::peek_batch;
using dds::peek_end_of_stream;

/// Where and how to write the recording.
struct SinkOptions {
  std::string dir;                   ///< files DIR/chorus-<UTC start>-NNN.mcap
  mcap::WriterOptions writer;
  std::uint64_t split_bytes = 0;     ///< start a new file past this size (0: never)
  double split_seconds = 0;          ///< start a new file after this long (0: never)
};

/// The MCAP files of one recording: one schema (the IDL, omgidl) and one channel (cdr) per
/// topic in every file; files split by size or duration, never overwritten.
class RecordingSink {
 public:
  /// Opens the first file; throws mcap::McapError when it cannot be created.
  RecordingSink(SinkOptions options, std::vector<TopicSpec> topics);
  /// Appends one sample of topic `topic` (index into the topics given).
  void write(std::size_t topic, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
             const std::vector<unsigned char>& payload);
  /// Hands the open chunk to the OS (bounds what a kill -9 can lose to the last chunk).
  void flush();
  /// Finishes the open file (summary, footer, fsync); idempotent.
  void close();

  /// Files started so far.
  const std::vector<std::string>& files() const { return files_; }
  /// Bytes of every file so far.
  std::uint64_t bytes() const;
  /// Messages written so far.
  std::uint64_t messages() const { return messages_; }
  /// Messages written so far per topic (index into the topics given).
  const std::vector<std::uint64_t>& topic_messages() const { return topic_messages_; }
  /// Uncompressed / compressed chunk bytes (0 before the first closed chunk).
  double compression_ratio() const;
  /// Uncompressed / compressed chunk bytes so far (closed chunks of every file).
  std::uint64_t uncompressed_bytes() const;
  /// See uncompressed_bytes().
  std::uint64_t compressed_bytes() const;

 private:
  void open_next();
  bool split_due() const;

  SinkOptions options_;
  std::vector<TopicSpec> topics_;
  std::unique_ptr<mcap::Writer> writer_;
  std::vector<std::uint16_t> channels_;
  std::vector<std::string> files_;
  std::string stem_;
  std::chrono::steady_clock::time_point file_start_;
  struct Latched {
    bool set = false;
    std::uint64_t log_time = 0, publish_time = 0;
    std::vector<unsigned char> payload;
  };
  std::vector<Latched> latched_;
  std::uint64_t messages_ = 0;
  std::vector<std::uint64_t> topic_messages_;
  std::uint64_t closed_bytes_ = 0, closed_uncompressed_ = 0, closed_compressed_ = 0;
};

/// Follows one actor's transition stream through the batch headers: next sequence number,
/// steps recorded, gaps; and whether its EndOfStream and every step before it are recorded.
class StreamTracker {
 public:
  /// Counts batch `batch`; batches of another actor than the first one seen are ignored.
  void on_batch(const BatchHeader& batch);
  /// Notes the actor's end of stream (another actor's is ignored once one is followed).
  void on_end(const EndOfStreamFields& end);
  /// The end of stream is known and every step before it was recorded.
  bool complete() const { return end_ && next_seq_ >= end_->total_steps; }
  /// The end of stream is known.
  bool ended() const { return end_.has_value(); }
  std::uint64_t steps() const { return steps_; }        ///< steps recorded
  std::uint64_t next_seq() const { return next_seq_; }  ///< one past the last step recorded
  std::uint64_t gaps() const { return gaps_; }          ///< sequence gaps seen
  std::uint64_t steps_missed() const { return steps_missed_; }
  std::uint64_t total_steps() const { return end_ ? end_->total_steps : 0; }  ///< from the end of stream
  std::uint64_t actor_id() const { return actor_id_; }  ///< the actor followed (0 before its first sample)
  std::uint32_t epoch() const { return epoch_; }         ///< its epoch

 private:
  bool follows(std::uint64_t actor_id, std::uint32_t epoch);
  bool following_ = false;
  std::uint64_t actor_id_ = 0;
  std::uint32_t epoch_ = 0;
  std::uint64_t next_seq_ = 0, steps_ = 0, gaps_ = 0, steps_missed_ = 0;
  std::optional<EndOfStreamFields> end_;
};

}  // namespace chorus::record
