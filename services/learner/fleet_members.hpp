#pragma once
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "chorus/dds/messages.hpp"

namespace chorus {

/// The actors of a named system whose streams a learner consumes (a fleet, docs/fleet.md): who
/// they are, their current epoch, and how each stream stands (status steps, end of stream,
/// last heard). Fed what the readers took; knows nothing of DDS itself.
///
/// An actor joins with its EnvSpec when its environment, tasks and flow are the first actor's
/// (same_stream_kind); another is ignored. A new epoch of a member is its restart. A member
/// whose EnvSpec writer is lost before it announced its end is gone (killed; its stream is
/// dropped); one lost after its EndOfStream stays, ended.
class FleetMembers {
 public:
  using Clock = std::chrono::steady_clock;

  /// One actor of the fleet.
  struct Member {
    std::uint32_t epoch = 0;
    std::uint64_t publisher = 0;             ///< its EnvSpec writer
    std::uint64_t status_steps = 0;          ///< its last ActorStatus step count
    std::optional<std::uint64_t> end_total;  ///< its EndOfStream's step count (current epoch)
    Clock::time_point quiet_since;           ///< its last batch, or its EndOfStream
    bool data_seen = false;                  ///< a batch of it arrived
    bool writer_lost = false;                ///< its EnvSpec writer left (after its end)
  };

  /// What an offered EnvSpec was to the fleet.
  enum class Offer { kKnown, kJoined, kRestarted, kIncompatible };

  /// A fleet of the first actor `first` (announced by writer `publisher`).
  FleetMembers(const dds::EnvSpecMsg& first, std::uint64_t publisher, Clock::time_point now);

  /// An EnvSpec sample from writer `publisher`.
  Offer offer(const dds::EnvSpecMsg& spec, std::uint64_t publisher, Clock::time_point now);
  /// Writer `publisher` is gone: the id of the member it killed (gone before its end; removed),
  /// none otherwise.
  std::optional<std::uint64_t> lost(std::uint64_t publisher);
  /// A batch of `actor_id` at `now`; false when it is no member (its batch is foreign).
  bool heard(std::uint64_t actor_id, Clock::time_point now);
  /// Its ActorStatus step count.
  void status(std::uint64_t actor_id, std::uint64_t steps);
  /// Its EndOfStream (ignored for another epoch or a second time); true when taken.
  bool ended(const dds::EndOfStreamMsg& eos, Clock::time_point now);

  /// The members, by actor id.
  const std::map<std::uint64_t, Member>& members() const { return members_; }
  /// The first actor's EnvSpec (what every member's stream is like).
  const dds::EnvSpecMsg& first() const { return first_; }
  /// Members killed so far (gone before their end).
  std::uint64_t departures() const { return departures_; }

 private:
  dds::EnvSpecMsg first_;
  std::map<std::uint64_t, Member> members_;
  std::uint64_t departures_ = 0;
};

}  // namespace chorus
