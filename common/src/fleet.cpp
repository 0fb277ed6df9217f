#include "chorus/fleet.hpp"

#include <string>

#include "chorus/demand.hpp"
#include "chorus/environment.hpp"

namespace chorus {

void add_counter_delta(LearnerCounters& total, const LearnerCounters& before, const LearnerCounters& after) {
#define CHORUS_ADD_DELTA(name) total.name += after.name - before.name;
  CHORUS_ADD_DELTA(transitions_seen)
  CHORUS_ADD_DELTA(steps_trained)
  CHORUS_ADD_DELTA(steps_skipped_other)
  CHORUS_ADD_DELTA(trace_resets)
  CHORUS_ADD_DELTA(gaps)
  CHORUS_ADD_DELTA(steps_missed)
  CHORUS_ADD_DELTA(duplicates)
  CHORUS_ADD_DELTA(epoch_changes)
  CHORUS_ADD_DELTA(bad_batches)
  CHORUS_ADD_DELTA(nonfinite_updates)
#undef CHORUS_ADD_DELTA
  // A counter added to LearnerCounters must be added above too.
  static_assert(sizeof(LearnerCounters) == 10 * sizeof(std::uint64_t), "add_counter_delta lists every counter");
}

FleetLearner::FleetLearner(const Policy& policy, std::size_t task, std::size_t num_rewards, LearnerOptions options,
                           std::size_t max_streams)
    : learner_(policy, task, num_rewards, options), max_streams_(max_streams) {
  if (max_streams == 0) throw InputError("stream limit 0 is out of range (expected at least 1 stream)");
}

BatchProblem FleetLearner::consume(const TransitionBatch& batch, const EnvShape& shape) {
  const BatchProblem problem = check(batch, shape);
  if (problem == BatchProblem::kOk) consume_steps(batch, 0, batch.size());
  return problem;
}

void FleetLearner::evict_least_recent() {
  auto oldest = table_.end();
  for (auto it = table_.begin(); it != table_.end(); ++it)
    if (!it->second.info.active && (oldest == table_.end() || it->second.info.last_fed < oldest->second.info.last_fed))
      oldest = it;
  CHORUS_DEMAND(oldest != table_.end(), "a full table of two or more streams has an idle one");
  table_.erase(oldest);
  ++evictions_;
}

void FleetLearner::activate(std::uint64_t actor_id) {
  if (have_active_ && active_ == actor_id) return;
  auto found = table_.find(actor_id);
  bool adopt = false;  // the new stream takes the Learner's ownerless traces as they are
  if (found == table_.end()) {
    if (max_streams_ == 1 && have_active_) {
      // One slot: the new actor takes it over as a single Learner would (the Learner sees a
      // new actor: traces reset, Δθ̄ kept, an epoch change counted).
      table_.clear();
      ++evictions_;
      have_active_ = false;
    } else if (table_.size() >= max_streams_) {
      evict_least_recent();
    }
    found = table_.emplace(actor_id, Entry{}).first;
    found->second.info.id.actor_id = actor_id;
    // The first stream adopts the Learner's traces (fresh, or a checkpoint's); later ones
    // start from fresh traces.
    adopt = !have_active_;
    if (!adopt) found->second.traces = learner_.fresh_stream();
  }
  if (!adopt) {
    learner_.swap_stream(found->second.traces);  // this stream's traces in, the active ones out ...
    if (have_active_) {
      Entry& outgoing = table_.at(active_);
      outgoing.traces = std::move(found->second.traces);  // ... parked with their stream
      outgoing.info.active = false;
    }
    found->second.traces = StreamTraces{};  // (ownerless ones, after a drop, are discarded)
  }
  found->second.info.active = true;
  have_active_ = true;
  active_ = actor_id;
}

void FleetLearner::consume_steps(const TransitionBatch& batch, std::size_t begin, std::size_t end) {
  activate(batch.actor_id);
  Entry& entry = table_.at(batch.actor_id);
  const LearnerCounters before = learner_.counters();
  learner_.consume_steps(batch, begin, end);
  add_counter_delta(entry.info.counters, before, learner_.counters());
  entry.info.id.epoch = batch.epoch;
  entry.info.next_seq = learner_.next_seq();
  entry.info.last_fed = ++batches_fed_;
}

bool FleetLearner::drop(std::uint64_t actor_id) {
  const auto found = table_.find(actor_id);
  if (found == table_.end()) return false;
  if (found->second.info.active) {
    StreamTraces blank = learner_.fresh_stream();
    learner_.swap_stream(blank);  // the dropped stream's traces leave the Learner
    have_active_ = false;
  }
  table_.erase(found);
  return true;
}

std::optional<std::uint64_t> FleetLearner::next_seq_of(std::uint64_t actor_id) const {
  const auto found = table_.find(actor_id);
  if (found == table_.end()) return std::nullopt;
  return found->second.info.next_seq;
}

std::vector<StreamInfo> FleetLearner::streams() const {
  std::vector<StreamInfo> out;
  out.reserve(table_.size());
  for (const auto& [actor_id, entry] : table_) out.push_back(entry.info);
  return out;
}

}  // namespace chorus
