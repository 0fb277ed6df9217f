#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>

namespace chorus {

/// Which stream a batch belongs to: its actor and that actor's start (epoch).
struct StreamId {
  std::uint64_t actor_id = 0;
  std::uint32_t epoch = 0;
  bool operator==(const StreamId& other) const { return actor_id == other.actor_id && epoch == other.epoch; }
  bool operator!=(const StreamId& other) const { return !(*this == other); }
};

/// What a learner does where its cadence stops it (the in-process runner and the learner
/// service give their own; nothing here knows of DDS).
struct CadenceHooks {
  /// Learns steps [offset, offset + count) of the batch being fed.
  std::function<void(std::size_t offset, std::size_t count)> learn;
  /// The learner's next stream step (how far its learning got).
  std::function<std::uint64_t()> position;
  /// Evaluates θ as it stands, as the value at actor step `step`.
  std::function<void(std::uint64_t step)> evaluate;
  /// Publishes θ as it stands (may be empty: the in-process runner shares θ directly).
  std::function<void()> publish;
};

/// The one loop of evaluations and publications along the actor's step count, shared by
/// run_trial and chorus-learner so that both stay bit-for-bit equal: an evaluation at every
/// multiple of eval_every and a publication at every multiple of publish_every, a batch split
/// at each (reading θ changes no later number, so any cadence learns the same θ).
///
/// The first batch evaluates at its first step. A new stream (other actor or epoch) restarts
/// the boundaries after its first step. Boundaries lost in a gap are caught up once, at the
/// next batch: θ did not move during the gap, so it is θ at the first of them. An evaluation
/// boundary inside a batch the learner refused is skipped (θ never stood at that step).
class LearnerCadence {
 public:
  /// publish_every == kNever: no publications.
  static constexpr std::uint64_t kNever = 0;

  /// Evaluates every `eval_every` (>= 1) and publishes every `publish_every` steps via `hooks`.
  LearnerCadence(std::uint64_t eval_every, std::uint64_t publish_every, CadenceHooks hooks);

  /// Starts `stream` at `first_seq`: evaluates there (first start only) and sets the
  /// boundaries after it. feed() calls it for a batch of a new stream.
  void begin(StreamId stream, std::uint64_t first_seq);
  /// Feeds the batch [first_seq, first_seq + size) of `stream` through the hooks.
  void feed(StreamId stream, std::uint64_t first_seq, std::size_t size);
  /// The final evaluation: at position() unless the last one was there; nothing before begin().
  void finish();

  /// True once a stream has begun.
  bool started() const { return started_; }
  /// The stream of the last batch.
  StreamId stream() const { return stream_; }
  /// Step of the last evaluation, if any.
  std::optional<std::uint64_t> last_evaluation() const { return last_evaluation_; }
  /// The next evaluation boundary.
  std::uint64_t next_evaluation() const { return next_eval_; }
  /// The next publication boundary (max of uint64 when never).
  std::uint64_t next_publication() const { return next_publish_; }

 private:
  std::uint64_t next_multiple(std::uint64_t x, std::uint64_t every) const;
  void evaluate(std::uint64_t step);
  void publish();
  void catch_up(std::uint64_t first_seq);

  static constexpr std::uint64_t kFar = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t eval_every_;
  std::uint64_t publish_every_;
  CadenceHooks hooks_;
  bool started_ = false;
  StreamId stream_;
  std::uint64_t next_eval_ = 0;
  std::uint64_t next_publish_ = kFar;
  std::optional<std::uint64_t> last_evaluation_;
};

}  // namespace chorus
