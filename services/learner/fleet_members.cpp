#include "fleet_members.hpp"

#include <spdlog/spdlog.h>

#include "actor_follower.hpp"

namespace chorus {

FleetMembers::FleetMembers(const dds::EnvSpecMsg& first, std::uint64_t publisher, Clock::time_point now)
    : first_(first) {
  Member& m = members_[first.actor_id];
  m.epoch = first.epoch;
  m.publisher = publisher;
  m.quiet_since = now;
}

FleetMembers::Offer FleetMembers::offer(const dds::EnvSpecMsg& spec, std::uint64_t publisher, Clock::time_point now) {
  const auto found = members_.find(spec.actor_id);
  if (found != members_.end()) {
    Member& m = found->second;
    m.publisher = publisher;
    m.writer_lost = false;
    if (m.epoch == spec.epoch) return Offer::kKnown;
    spdlog::warn("fleet: actor {:016x} restarted (epoch {} -> {}); its stream continues on the new epoch",
                 spec.actor_id, m.epoch, spec.epoch);
    m = Member{};
    m.epoch = spec.epoch;
    m.publisher = publisher;
    m.quiet_since = now;
    return Offer::kRestarted;
  }
  if (!same_stream_kind(spec, first_)) {
    spdlog::warn("fleet: ignoring actor {:016x}: its environment, tasks or flow differ from actor {:016x}'s",
                 spec.actor_id, first_.actor_id);
    return Offer::kIncompatible;
  }
  Member& m = members_[spec.actor_id];
  m.epoch = spec.epoch;
  m.publisher = publisher;
  m.quiet_since = now;
  spdlog::info("fleet: actor {:016x} epoch {} joined ({} actors)", spec.actor_id, spec.epoch, members_.size());
  return Offer::kJoined;
}

std::optional<std::uint64_t> FleetMembers::lost(std::uint64_t publisher) {
  for (auto it = members_.begin(); it != members_.end(); ++it) {
    if (it->second.publisher != publisher || it->second.writer_lost) continue;
    if (it->second.end_total) {
      it->second.writer_lost = true;  // ended first: it stays, ended
      return std::nullopt;
    }
    const std::uint64_t actor_id = it->first;
    members_.erase(it);
    ++departures_;
    spdlog::warn("fleet: actor {:016x} is gone without ending its stream (lease expired): its stream is dropped, "
                 "{} actors left",
                 actor_id, members_.size());
    return actor_id;
  }
  return std::nullopt;
}

bool FleetMembers::heard(std::uint64_t actor_id, Clock::time_point now) {
  const auto found = members_.find(actor_id);
  if (found == members_.end()) return false;
  found->second.quiet_since = now;
  found->second.data_seen = true;
  return true;
}

void FleetMembers::status(std::uint64_t actor_id, std::uint64_t steps) {
  if (const auto found = members_.find(actor_id); found != members_.end()) found->second.status_steps = steps;
}

bool FleetMembers::ended(const dds::EndOfStreamMsg& eos, Clock::time_point now) {
  const auto found = members_.find(eos.actor_id);
  if (found == members_.end() || found->second.epoch != eos.epoch || found->second.end_total) return false;
  found->second.end_total = eos.total_steps;
  found->second.quiet_since = now;
  spdlog::info("fleet: actor {:016x} announced the end of its stream at {} steps", eos.actor_id, eos.total_steps);
  return true;
}

}  // namespace chorus
