#include <catch2/catch.hpp>

#include "actor_follower.hpp"
#include "env_spec_fixture.hpp"

using namespace chorus;
using chorus::test::spec_of;
using Clock = ActorFollower::Clock;

namespace {

constexpr std::uint64_t kFirstWriter = 11;
constexpr std::uint64_t kSecondWriter = 22;

}  // namespace

TEST_CASE("a restarted actor is followed on its new epoch at once", "[follower]") {
  const Clock::time_point t0 = Clock::now();
  ActorFollower follower(spec_of(1, 5), kFirstWriter, 0, t0);
  CHECK(follower.lost(kFirstWriter));
  CHECK(follower.gone());
  CHECK(follower.offer(spec_of(1, 6), kSecondWriter) == ActorFollower::Offer::kSameActor);
  CHECK_FALSE(follower.gone());
  CHECK(follower.spec().epoch == 6);
  CHECK_FALSE(follower.maybe_switch(t0 + std::chrono::seconds(10)));  // no candidate: nothing to switch to
  CHECK_FALSE(follower.lost(kFirstWriter));  // the old writer no longer counts
  CHECK(follower.lost(kSecondWriter));
}

TEST_CASE("a replacement waits while the followed actor is heard, then follows its silence", "[follower]") {
  const Clock::time_point t0 = Clock::now();
  ActorFollower follower(spec_of(1, 5), kFirstWriter, 0, t0);
  CHECK(follower.offer(spec_of(2, 9), kSecondWriter) == ActorFollower::Offer::kCandidate);
  follower.heard(t0 + std::chrono::seconds(2));
  CHECK_FALSE(follower.maybe_switch(t0 + std::chrono::seconds(4)));  // heard 2 s ago
  CHECK(follower.spec().actor_id == 1);
  CHECK(follower.maybe_switch(t0 + std::chrono::milliseconds(5100)));  // silent for 3.1 s
  CHECK(follower.spec().actor_id == 2);
  CHECK(follower.spec().epoch == 9);
  CHECK_FALSE(follower.candidate());
  CHECK_FALSE(follower.maybe_switch(t0 + std::chrono::seconds(60)));
  CHECK(follower.lost(kSecondWriter));  // the replacement's writer is now the followed one
}

TEST_CASE("a replacement is followed at once when the followed actor's writer is lost", "[follower]") {
  const Clock::time_point t0 = Clock::now();
  ActorFollower follower(spec_of(1, 5), kFirstWriter, 0, t0);
  follower.offer(spec_of(2, 9), kSecondWriter);
  CHECK(follower.lost(kFirstWriter));
  CHECK_FALSE(follower.lost(kFirstWriter));  // reported once
  CHECK(follower.maybe_switch(t0));
  CHECK(follower.spec().actor_id == 2);
  CHECK_FALSE(follower.gone());
}

TEST_CASE("an actor with another environment, tasks or flow is never followed", "[follower]") {
  const Clock::time_point t0 = Clock::now();
  ActorFollower follower(spec_of(1, 5), kFirstWriter, 0, t0);
  dds::EnvSpecMsg other_tasks = spec_of(2, 1);
  other_tasks.shape.reward_names = {"goal0"};
  dds::EnvSpecMsg other_flow = spec_of(3, 1);
  other_flow.flow = "realtime";
  dds::EnvSpecMsg other_config = spec_of(4, 1);
  other_config.config_text = "another maze";
  for (const dds::EnvSpecMsg& spec : {other_tasks, other_flow, other_config})
    CHECK(follower.offer(spec, kSecondWriter) == ActorFollower::Offer::kIncompatible);
  follower.lost(kFirstWriter);
  CHECK_FALSE(follower.maybe_switch(t0 + std::chrono::seconds(10)));
  CHECK(follower.spec().actor_id == 1);
}

TEST_CASE("with --actor-id only that actor is ever followed", "[follower]") {
  const Clock::time_point t0 = Clock::now();
  ActorFollower follower(spec_of(1, 5), kFirstWriter, 1, t0);
  CHECK(follower.offer(spec_of(2, 9), kSecondWriter) == ActorFollower::Offer::kIgnored);
  follower.lost(kFirstWriter);
  CHECK_FALSE(follower.maybe_switch(t0 + std::chrono::seconds(10)));
}

TEST_CASE("a replacement whose writer is lost before the switch is dropped", "[follower]") {
  const Clock::time_point t0 = Clock::now();
  ActorFollower follower(spec_of(1, 5), kFirstWriter, 0, t0);
  follower.offer(spec_of(2, 9), kSecondWriter);
  CHECK_FALSE(follower.lost(kSecondWriter));
  CHECK_FALSE(follower.candidate());
  CHECK_FALSE(follower.maybe_switch(t0 + std::chrono::seconds(10)));
  CHECK(follower.spec().actor_id == 1);
}
