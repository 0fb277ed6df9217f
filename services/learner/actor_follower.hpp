#pragma once
#include <chrono>
#include <cstdint>
#include <optional>

#include "chorus/dds/messages.hpp"

namespace chorus {

/// True when the streams of `a` and `b` are of one kind: the same environment (and
/// configuration), tasks and flow mode, so that one learner may learn both.
bool same_stream_kind(const dds::EnvSpecMsg& a, const dds::EnvSpecMsg& b);

/// Which actor a learner follows, and when it moves on to a replacement. Fed what the EnvSpec
/// reader took (samples with their writer, lost writers) and when the followed actor was last
/// heard from; knows nothing of DDS itself.
///
/// A replacement with the same environment, tasks and flow mode is followed once the current
/// actor is gone (its EnvSpec writer lost) or silent (no batch and no status for
/// `silence_seconds`): the Learner then sees a new stream and resets its trace. Candidates wait
/// until then. A new EnvSpec of the followed actor itself (a restart) is taken at once.
class ActorFollower {
 public:
  using Clock = std::chrono::steady_clock;

  /// What an offered EnvSpec was to the follower.
  enum class Offer {
    kIgnored,       ///< another actor than --actor-id, or an invalid sample
    kSameActor,     ///< the followed actor (its epoch and writer are updated)
    kIncompatible,  ///< another environment, tasks or flow: never followed
    kCandidate,     ///< a possible replacement, followed when the current actor goes
  };

  /// Follows `spec`, announced by writer `publisher`; `only_actor` != 0 restricts every later
  /// choice to that actor id.
  ActorFollower(dds::EnvSpecMsg spec, std::uint64_t publisher, std::uint64_t only_actor, Clock::time_point now,
                double silence_seconds = 3.0);

  /// An EnvSpec sample from writer `publisher`.
  Offer offer(const dds::EnvSpecMsg& spec, std::uint64_t publisher);
  /// Writer `publisher` is gone; returns true when it was the followed actor's.
  bool lost(std::uint64_t publisher);
  /// The followed actor was heard from (a batch or an ActorStatus) at `now`.
  void heard(Clock::time_point now) { last_heard_ = now; }
  /// Moves to the candidate when the followed actor is gone or silent at `now`; true if it did.
  bool maybe_switch(Clock::time_point now);

  /// The EnvSpec of the followed actor (its epoch updated on restarts).
  const dds::EnvSpecMsg& spec() const { return spec_; }
  /// True when the followed actor's EnvSpec writer is lost and no replacement came yet.
  bool gone() const { return gone_; }
  /// The waiting replacement, if any.
  const std::optional<dds::EnvSpecMsg>& candidate() const { return candidate_; }

 private:
  dds::EnvSpecMsg spec_;
  std::uint64_t publisher_;
  std::uint64_t only_actor_;
  double silence_seconds_;
  Clock::time_point last_heard_;
  bool gone_ = false;
  std::optional<dds::EnvSpecMsg> candidate_;
  std::uint64_t candidate_publisher_ = 0;
};

}  // namespace chorus
