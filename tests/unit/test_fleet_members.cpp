#include <catch2/catch.hpp>

#include "env_spec_fixture.hpp"
#include "fleet_members.hpp"

using namespace chorus;
using Clock = FleetMembers::Clock;

namespace {

dds::EnvSpecMsg member_spec(std::uint64_t actor_id, std::uint32_t epoch, const std::string& flow = "realtime") {
  return test::spec_of(actor_id, epoch, flow);
}

dds::EndOfStreamMsg end_of(std::uint64_t actor_id, std::uint32_t epoch, std::uint64_t steps) {
  dds::EndOfStreamMsg eos;
  eos.actor_id = actor_id;
  eos.epoch = epoch;
  eos.total_steps = steps;
  return eos;
}

}  // namespace

TEST_CASE("fleet members join, restart, and are refused when their stream is of another kind", "[fleet]") {
  const Clock::time_point t0 = Clock::now();
  FleetMembers fleet(member_spec(1, 5), 11, t0);
  CHECK(fleet.offer(member_spec(1, 5), 11, t0) == FleetMembers::Offer::kKnown);
  CHECK(fleet.offer(member_spec(2, 7), 22, t0) == FleetMembers::Offer::kJoined);
  CHECK(fleet.offer(member_spec(3, 1, "lossless"), 33, t0) == FleetMembers::Offer::kIncompatible);
  CHECK(fleet.members().size() == 2);
  CHECK(fleet.heard(2, t0));
  CHECK_FALSE(fleet.heard(3, t0));  // not a member: its batches are foreign
  fleet.status(2, 900);
  CHECK(fleet.members().at(2).status_steps == 900);
  CHECK(fleet.offer(member_spec(2, 8), 23, t0) == FleetMembers::Offer::kRestarted);
  CHECK(fleet.members().at(2).epoch == 8);
  CHECK(fleet.members().at(2).status_steps == 0);  // the new run starts afresh
  CHECK_FALSE(fleet.members().at(2).data_seen);
}

TEST_CASE("a fleet member lost before its end is gone, one lost after its end stays ended", "[fleet]") {
  const Clock::time_point t0 = Clock::now();
  FleetMembers fleet(member_spec(1, 5), 11, t0);
  fleet.offer(member_spec(2, 7), 22, t0);
  CHECK_FALSE(fleet.lost(99));  // no member's writer
  CHECK_FALSE(fleet.ended(end_of(1, 4, 100), t0));  // another epoch's end
  CHECK(fleet.ended(end_of(1, 5, 100), t0));
  CHECK_FALSE(fleet.ended(end_of(1, 5, 100), t0));  // once
  CHECK_FALSE(fleet.lost(11));                      // ended first: it stays
  CHECK(fleet.members().at(1).writer_lost);
  CHECK(*fleet.members().at(1).end_total == 100);
  const std::optional<std::uint64_t> gone = fleet.lost(22);
  REQUIRE(gone);
  CHECK(*gone == 2);
  CHECK(fleet.members().count(2) == 0);
  CHECK(fleet.departures() == 1);
  CHECK(fleet.offer(member_spec(2, 9), 24, t0) == FleetMembers::Offer::kJoined);  // it may come back
}
