#pragma once
// A recording read back: the stream of one actor and epoch as chorus-record wrote it to MCAP
// files, decoded and replayed in file order (chorus-learner --history, chorus-bench replay;
// docs/recording.md, "Learning from a recording"). No Fast DDS header: the CDR decoding is
// wire_codec's.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "chorus/dds/messages.hpp"
#include "chorus/transition.hpp"

namespace chorus::dds {

/// The MCAP files named by `flag` (e.g. --history): each PATH is a file, or a directory whose
/// *.mcap files are taken in name order (the recorder's names sort by start time). Throws
/// InputError for a path that does not exist or a directory without recordings.
std::vector<std::string> expand_recording_paths(const std::vector<std::string>& paths, const std::string& flag);

/// What a replay found, for the log and the learner's summary.
struct HistoryReport {
  std::uint64_t files = 0;
  std::uint64_t batches = 0;          ///< batches of the followed stream handed out
  std::uint64_t other_batches = 0;    ///< batches of other actors or epochs, skipped
  std::uint64_t skipped_batches = 0;  ///< batches wholly before the replay's first step, skipped undecoded
  std::uint64_t next_seq = 0;         ///< one past the last recorded step of the stream
  std::vector<std::string> truncations;  ///< one line per file that ends early (recorder killed)
};

/// The recorded stream of one actor and epoch: the first EnvSpec of the first file says
/// which; an EnvSpec of another environment, actor or epoch in a later file is refused.
class RecordedStream {
 public:
  /// Called for each recorded batch of the stream, in file order.
  using BatchSink = std::function<void(const TransitionBatch&)>;

  /// Reads the EnvSpec of `files` (expanded); throws InputError naming the file when the first
  /// one has no EnvSpec before its first transition, or mcap::McapError when it is corrupt.
  explicit RecordedStream(std::vector<std::string> files);

  /// The EnvSpec of the recorded stream.
  const EnvSpecMsg& spec() const { return spec_; }
  /// The EndOfStream's total, when a file holds the stream's end.
  std::optional<std::uint64_t> end_total() const { return end_total_; }
  /// false: replay() hands out the batches without their raw signals, skipped undecoded
  /// (decode_without_signals: a learner without --reward); true (the default): with them.
  void set_decode_signals(bool decode) { with_signals_ = decode; }

  /// Replays every file, decoding each batch into `buffer` and handing those that end after
  /// `from_seq` to `sink` (`buffer` is what the sink gets, so no batch is copied); a batch that
  /// ends at or before `from_seq` is recognized by its CDR header and not decoded. Throws
  /// InputError for a file of another stream and mcap::McapError naming the file and offset
  /// of a corrupt chunk (no message of that chunk is handed out). Files may still be growing:
  /// a replay reads each up to its last complete chunk, and a later replay reads further.
  HistoryReport replay(std::uint64_t from_seq, TransitionBatch& buffer, const BatchSink& sink);

 private:
  void check_spec(const std::string& file, const EnvSpecMsg& spec) const;

  std::vector<std::string> files_;
  EnvSpecMsg spec_;
  std::optional<std::uint64_t> end_total_;
  bool with_signals_ = true;
};

}  // namespace chorus::dds
