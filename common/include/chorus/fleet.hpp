#pragma once
#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

#include <optional>

#include "chorus/cadence.hpp"
#include "chorus/learner.hpp"

namespace chorus {

/// What a FleetLearner knows of one stream, for status and the monitor.
struct StreamInfo {
  StreamId id;                  ///< the actor and the epoch of its latest batch
  std::uint64_t next_seq = 0;   ///< the stream's next expected sequence number
  std::uint64_t last_fed = 0;   ///< the FleetLearner's batch count when this stream last fed it
  bool active = false;          ///< its traces are the ones in the Learner now
  LearnerCounters counters;     ///< this stream's share of the Learner's counters
};

/// One task learner fed by the streams of several actors (a fleet), docs/fleet.md. θ, the
/// baseline, the critic's w and r̄ and the RMSProp mean squares are shared; each actor's
/// stream keeps its own StreamTraces (L, ē, Δθ̄, the critic's z and z_θ, its waiting step, its
/// next sequence number, so a gap or a new epoch resets that stream only). A batch is learned
/// by the Learner with its stream's traces swapped in, so one stream is exactly the Learner.
///
/// The table holds one stream per actor id: a batch of a known actor with another epoch is
/// that actor's restart, handled as the Learner handles one (its traces reset, its Δθ̄ kept,
/// counted as an epoch change). At most `max_streams` streams are kept: a batch of a new actor
/// past that evicts the stream fed least recently (its traces are dropped; if it comes back it
/// starts afresh). With max_streams = 1 the one slot follows whichever actor fed it last,
/// exactly as a single Learner does.
class FleetLearner {
 public:
  /// A learner for reward channel `task` (of `num_rewards`) with `policy` (which must outlive
  /// it), keeping at most `max_streams` streams. Throws InputError on bad options or a
  /// max_streams of 0.
  FleetLearner(const Policy& policy, std::size_t task, std::size_t num_rewards, LearnerOptions options,
               std::size_t max_streams);

  /// check() then consume_steps() over the whole batch. Returns the validation result.
  BatchProblem consume(const TransitionBatch& batch, const EnvShape& shape);
  /// Validates a batch against `shape` (a refused one is counted by the Learner).
  BatchProblem check(const TransitionBatch& batch, const EnvShape& shape) { return learner_.check(batch, shape); }
  /// Learns from steps [begin, end) of an accepted batch with the traces of its actor's stream
  /// (opened, or evicting the least recently fed one, when new).
  void consume_steps(const TransitionBatch& batch, std::size_t begin, std::size_t end);
  /// Forgets the stream of `actor_id` (its actor is gone, e.g. its lease expired); true when
  /// there was one. θ and everything shared are kept.
  bool drop(std::uint64_t actor_id);

  /// The shared Learner: θ, counters over all streams, windows, checkpoints. Its next_seq() is
  /// the active stream's.
  Learner& learner() { return learner_; }
  /// The shared Learner (read only).
  const Learner& learner() const { return learner_; }
  /// Every stream kept, ordered by actor id.
  std::vector<StreamInfo> streams() const;
  /// The next expected sequence number of `actor_id`'s stream; none when it has no stream.
  std::optional<std::uint64_t> next_seq_of(std::uint64_t actor_id) const;
  /// Number of streams kept (at most max_streams()).
  std::size_t num_streams() const { return table_.size(); }
  /// The stream limit.
  std::size_t max_streams() const { return max_streams_; }
  /// Streams evicted by the limit so far.
  std::uint64_t evictions() const { return evictions_; }

 private:
  struct Entry {
    StreamTraces traces;  // empty vectors while this stream is the active one
    StreamInfo info;
  };
  void activate(std::uint64_t actor_id);
  void evict_least_recent();

  Learner learner_;
  std::size_t max_streams_;
  std::map<std::uint64_t, Entry> table_;
  bool have_active_ = false;
  std::uint64_t active_ = 0;
  std::uint64_t batches_fed_ = 0;
  std::uint64_t evictions_ = 0;
};

/// Adds the differences `after` − `before` of every counter to `total`.
void add_counter_delta(LearnerCounters& total, const LearnerCounters& before, const LearnerCounters& after);

}  // namespace chorus
