// Behavior schedules (schedule.hpp): parsing and which policy acts when.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "chorus/environment.hpp"
#include "chorus/schedule.hpp"
#include "chorus/transition.hpp"

using namespace chorus;

namespace {

const std::vector<std::string> kTasks = {"goal0", "goal1", "goal2", "goal3"};

/// Policy chosen at every step of [from, to) with a fixed known-set.
std::vector<std::int32_t> run(ScheduleCursor& cursor, std::uint64_t from, std::uint64_t to,
                              const std::vector<bool>& known) {
  std::vector<std::int32_t> out;
  for (std::uint64_t t = from; t < to; ++t) out.push_back(cursor.policy_at(t, known));
  return out;
}

/// The policy of each slot of `every` steps, requiring it to be constant within the slot.
std::vector<std::int32_t> per_slot(const std::vector<std::int32_t>& steps, std::size_t every) {
  std::vector<std::int32_t> slots;
  for (std::size_t i = 0; i < steps.size(); i += every) {
    for (std::size_t j = i; j < i + every && j < steps.size(); ++j) REQUIRE(steps[j] == steps[i]);
    slots.push_back(steps[i]);
  }
  return slots;
}

ScheduleCursor switching(std::uint64_t every) {
  return ScheduleCursor(BehaviorSchedule::parse("switching", every), kTasks);
}

}  // namespace

TEST_CASE("BehaviorSchedule::parse", "[schedule]") {
  const auto s = BehaviorSchedule::parse("switching");
  CHECK(s.kind == BehaviorSchedule::Kind::kSwitching);
  CHECK(s.switch_every == 500);
  CHECK(BehaviorSchedule::parse("switching", 100).switch_every == 100);
  CHECK(BehaviorSchedule::parse("fixed").kind == BehaviorSchedule::Kind::kFixed);
  const auto t = BehaviorSchedule::parse("task:goal2");
  CHECK(t.kind == BehaviorSchedule::Kind::kTask);
  CHECK(t.task == "goal2");
  for (const char* text : {"switching", "fixed", "task:goal2"})
    CHECK(BehaviorSchedule::parse(text).to_string() == text);
  for (const char* bad : {"", "random", "task:", "task", "switch", "fixed:1", " fixed"}) {
    INFO("'" << bad << "'");
    CHECK_THROWS_AS(BehaviorSchedule::parse(bad), InputError);
  }
  CHECK_THROWS_AS(BehaviorSchedule::parse("switching", 0), InputError);
}

TEST_CASE("switching rotates 0, 1, 2, 3 every switch_every steps", "[schedule]") {
  ScheduleCursor cursor = switching(500);
  const std::vector<bool> all(4, true);
  const auto slots = per_slot(run(cursor, 0, 6000, all), 500);
  CHECK(slots == std::vector<std::int32_t>{0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3});
  // Another slot length.
  ScheduleCursor fast = switching(7);
  CHECK(per_slot(run(fast, 0, 70, all), 7) == std::vector<std::int32_t>{0, 1, 2, 3, 0, 1, 2, 3, 0, 1});
}

TEST_CASE("switching skips unknown tasks, and tasks join and leave the rotation", "[schedule]") {
  SECTION("unknown tasks are skipped") {
    ScheduleCursor cursor = switching(10);
    CHECK(per_slot(run(cursor, 0, 60, {true, false, true, false}), 10) ==
          std::vector<std::int32_t>{0, 2, 0, 2, 0, 2});
  }
  SECTION("no known task: the initial policy") {
    ScheduleCursor cursor = switching(10);
    for (std::int32_t p : run(cursor, 0, 30, std::vector<bool>(4, false))) CHECK(p == kInitialPolicy);
  }
  SECTION("a task that becomes known joins, one forgotten leaves") {
    ScheduleCursor cursor = switching(10);
    std::vector<std::int32_t> slots = per_slot(run(cursor, 0, 30, {false, true, false, false}), 10);
    CHECK(slots == std::vector<std::int32_t>{1, 1, 1});
    // Task 3 becomes known (at a slot boundary): next after 1 is 3, then 1, 3, ...
    slots = per_slot(run(cursor, 30, 70, {false, true, false, true}), 10);
    CHECK(slots == std::vector<std::int32_t>{3, 1, 3, 1});
    // Task 0 joins too: after 1 comes 3, then 0, 1, 3.
    slots = per_slot(run(cursor, 70, 120, {true, true, false, true}), 10);
    CHECK(slots == std::vector<std::int32_t>{3, 0, 1, 3, 0});
    // Task 1 is forgotten: 0 and 3 alternate (after 0 comes 3).
    slots = per_slot(run(cursor, 120, 160, {true, false, false, true}), 10);
    CHECK(slots == std::vector<std::int32_t>{3, 0, 3, 0});
    // Everything is forgotten: the initial policy.
    for (std::int32_t p : run(cursor, 160, 180, std::vector<bool>(4, false))) CHECK(p == kInitialPolicy);
    // And a task that comes back is followed again.
    slots = per_slot(run(cursor, 180, 200, {false, false, true, false}), 10);
    CHECK(slots == std::vector<std::int32_t>{2, 2});
  }
  SECTION("never a task that is not known, even when forgotten mid-slot") {
    ScheduleCursor cursor = switching(10);
    std::vector<bool> known(4, true);
    for (std::uint64_t t = 0; t < 400; ++t) {
      if (t % 7 == 3) known[(t / 7) % 4] = !known[(t / 7) % 4];
      const std::int32_t p = cursor.policy_at(t, known);
      INFO("step " << t);
      CHECK(p >= kInitialPolicy);
      CHECK(p < 4);
      if (p >= 0) CHECK(known[static_cast<std::size_t>(p)]);
    }
  }
}

TEST_CASE("fixed: always the initial policy", "[schedule]") {
  ScheduleCursor cursor(BehaviorSchedule::parse("fixed"), kTasks);
  for (std::int32_t p : run(cursor, 0, 2000, std::vector<bool>(4, true))) CHECK(p == kInitialPolicy);
  for (std::int32_t p : run(cursor, 2000, 2100, std::vector<bool>(4, false))) CHECK(p == kInitialPolicy);
}

TEST_CASE("task:NAME: the initial policy until that task is known", "[schedule]") {
  ScheduleCursor cursor(BehaviorSchedule::parse("task:goal2"), kTasks);
  for (std::int32_t p : run(cursor, 0, 100, {true, true, false, true})) CHECK(p == kInitialPolicy);
  for (std::int32_t p : run(cursor, 100, 1200, {false, false, true, false})) CHECK(p == 2);
  for (std::int32_t p : run(cursor, 1200, 1300, std::vector<bool>(4, true))) CHECK(p == 2);
  for (std::int32_t p : run(cursor, 1300, 1400, {true, true, false, true})) CHECK(p == kInitialPolicy);
}
