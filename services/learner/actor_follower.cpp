#include "actor_follower.hpp"

#include <spdlog/spdlog.h>

#include <utility>

namespace chorus {

ActorFollower::ActorFollower(dds::EnvSpecMsg spec, std::uint64_t publisher, std::uint64_t only_actor,
                             Clock::time_point now, double silence_seconds)
    : spec_(std::move(spec)),
      publisher_(publisher),
      only_actor_(only_actor),
      silence_seconds_(silence_seconds),
      last_heard_(now) {}

bool same_stream_kind(const dds::EnvSpecMsg& a, const dds::EnvSpecMsg& b) {
  return a.shape.name == b.shape.name && a.config_text == b.config_text && a.shape.reward_names == b.shape.reward_names &&
         a.flow == b.flow;
}

ActorFollower::Offer ActorFollower::offer(const dds::EnvSpecMsg& spec, std::uint64_t publisher) {
  if (only_actor_ != 0 && spec.actor_id != only_actor_) return Offer::kIgnored;
  if (spec.actor_id == spec_.actor_id) {
    if (spec.epoch != spec_.epoch)
      spdlog::warn("actor {:016x} restarted (epoch {} -> {}); continuing on the new stream", spec.actor_id,
                   spec_.epoch, spec.epoch);
    spec_.epoch = spec.epoch;
    publisher_ = publisher;
    gone_ = false;
    return Offer::kSameActor;
  }
  if (!same_stream_kind(spec, spec_)) {
    spdlog::warn("ignoring actor {:016x}: its environment, tasks or flow differ from actor {:016x}'s", spec.actor_id,
                 spec_.actor_id);
    return Offer::kIncompatible;
  }
  spdlog::info("actor {:016x} is a possible replacement of {:016x}", spec.actor_id, spec_.actor_id);
  candidate_ = spec;
  candidate_publisher_ = publisher;
  return Offer::kCandidate;
}

bool ActorFollower::lost(std::uint64_t publisher) {
  if (candidate_ && publisher == candidate_publisher_) candidate_.reset();
  if (publisher != publisher_ || gone_) return false;
  gone_ = true;
  spdlog::warn("actor {:016x} is gone without ending its stream; waiting for a replacement", spec_.actor_id);
  return true;
}

bool ActorFollower::maybe_switch(Clock::time_point now) {
  if (!candidate_) return false;
  if (!gone_ && std::chrono::duration<double>(now - last_heard_).count() <= silence_seconds_) return false;
  spdlog::info("following actor {:016x} epoch {} (replaces {:016x})", candidate_->actor_id, candidate_->epoch,
               spec_.actor_id);
  spec_ = std::move(*candidate_);
  publisher_ = candidate_publisher_;
  candidate_.reset();
  gone_ = false;
  last_heard_ = now;
  return true;
}

}  // namespace chorus
