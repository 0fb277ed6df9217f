// BehaviorActor (actor.hpp): determinism, recorded behavior probabilities, schedules and
// sequence numbers.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "chorus/actor.hpp"
#include "chorus/demand.hpp"
#include "chorus/maze.hpp"
#include "chorus/policy.hpp"
#include "chorus/random.hpp"
#include "chorus/transition.hpp"

using namespace chorus;

namespace {

const std::string kMazePath = std::string(CHORUS_SOURCE_DIR) + "/deploy/envs/kimura24.maze";

/// The maze, a softmax policy and one random θ per task (kept alive for the actors).
struct MazeActors {
  MazeLayout layout = MazeLayout::load(kMazePath);
  TabularSoftmaxPolicy policy{layout.num_states(), 4};
  std::vector<std::vector<double>> theta;

  MazeActors() {
    Rng rng(404);
    theta.assign(layout.num_tasks, std::vector<double>(policy.num_params()));
    for (auto& t : theta)
      for (double& x : t) x = 1.5 * rng.normal();
  }

  /// An actor on a maze seeded `env_seed`, drawing actions from `seed`; with `all_known`
  /// every task's θ is set (version 10 + task).
  std::unique_ptr<BehaviorActor> make(const std::string& schedule, std::uint64_t env_seed, std::uint64_t seed,
                                      bool all_known, std::uint64_t switch_every = 50) {
    auto actor = std::make_unique<BehaviorActor>(std::make_unique<MazeEnvironment>(layout, env_seed), policy,
                                                 BehaviorSchedule::parse(schedule, switch_every), seed, 7, 3);
    if (all_known)
      for (std::size_t k = 0; k < theta.size(); ++k) actor->set_params(k, theta[k].data(), static_cast<std::uint32_t>(10 + k));
    return actor;
  }

  /// θ the recorded policy id stands for.
  const double* theta_of(std::int32_t id, const std::vector<double>& initial) const {
    return id == kInitialPolicy ? initial.data() : theta[static_cast<std::size_t>(id)].data();
  }
};

/// `n` steps into a fresh batch.
TransitionBatch run_batch(BehaviorActor& actor, std::size_t n) {
  TransitionBatch batch;
  actor.begin_batch(batch);
  batch.reserve(n);
  for (std::size_t i = 0; i < n; ++i) actor.step(batch);
  return batch;
}

bool same_batch(const TransitionBatch& a, const TransitionBatch& b) {
  return a.actor_id == b.actor_id && a.epoch == b.epoch && a.first_seq == b.first_seq &&
         a.observation_dim == b.observation_dim && a.action_dim == b.action_dim && a.num_rewards == b.num_rewards &&
         a.observations == b.observations && a.actions == b.actions && a.behavior_prob == b.behavior_prob &&
         a.behavior_policy == b.behavior_policy && a.param_version == b.param_version && a.rewards == b.rewards;
}

}  // namespace

TEST_CASE_METHOD(MazeActors, "BehaviorActor: the same seeds give identical batches", "[actor]") {
  auto a = make("switching", 1, 2, true), b = make("switching", 1, 2, true), c = make("switching", 1, 3, true);
  bool all_same_c = true;
  for (int k = 0; k < 3; ++k) {
    const auto ba = run_batch(*a, 137), bb = run_batch(*b, 137), bc = run_batch(*c, 137);
    CHECK(same_batch(ba, bb));
    all_same_c = all_same_c && ba.actions == bc.actions;
  }
  CHECK_FALSE(all_same_c);  // another action seed, other actions
}

TEST_CASE_METHOD(MazeActors, "BehaviorActor: batch header, consecutive sequence numbers, valid batches",
                 "[actor]") {
  auto actor = make("switching", 4, 5, true);
  std::uint64_t expected_first = 0;
  for (std::size_t n : {1u, 100u, 37u, 250u}) {
    const auto batch = run_batch(*actor, n);
    CHECK(batch.actor_id == 7);
    CHECK(batch.epoch == 3);
    CHECK(batch.first_seq == expected_first);
    CHECK(batch.observation_dim == 1);
    CHECK(batch.action_dim == 1);
    CHECK(batch.num_rewards == 4);
    CHECK(batch.size() == n);
    CHECK(validate_batch(batch, actor->shape()) == BatchProblem::kOk);
    expected_first += n;
    CHECK(actor->next_seq() == expected_first);
  }
}

TEST_CASE_METHOD(MazeActors, "BehaviorActor: behavior_prob is pi of the recorded action under the recorded policy",
                 "[actor]") {
  auto actor = make("switching", 8, 9, true, 50);
  const auto initial = policy.initial_params();
  for (int k = 0; k < 4; ++k) {
    const auto batch = run_batch(*actor, 150);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      const std::uint64_t seq = batch.first_seq + i;
      const std::int32_t id = batch.behavior_policy[i];
      INFO("seq " << seq);
      CHECK(id == static_cast<std::int32_t>((seq / 50) % 4));
      CHECK(batch.param_version[i] == static_cast<std::uint32_t>(10 + id));
      const double lp = policy.log_prob(theta_of(id, initial), batch.observation(i), batch.action(i));
      CHECK(batch.behavior_prob[i] == Approx(std::exp(lp)).epsilon(1e-12));
      double probs[4];
      policy.probabilities(theta_of(id, initial), static_cast<std::size_t>(batch.observation(i)[0]), probs);
      CHECK(batch.behavior_prob[i] == Approx(probs[static_cast<std::size_t>(batch.action(i)[0])]).epsilon(1e-12));
    }
    CHECK(actor->current_policy() == batch.behavior_policy.back());
  }
}

TEST_CASE_METHOD(MazeActors, "BehaviorActor: each step records s_t before the move and the rewards of the move",
                 "[actor]") {
  auto actor = make("switching", 10, 11, true, 50);
  const auto batch = run_batch(*actor, 5000);
  int goals = 0;
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const auto s = static_cast<std::size_t>(batch.observation(i)[0]);
    const auto a = static_cast<std::size_t>(batch.action(i)[0]);
    const int task = layout.goal_task(s, a);
    for (std::size_t k = 0; k < 4; ++k)
      CHECK(batch.reward(i)[k] == (static_cast<int>(k) == task ? kGoalReward : 0.0));
    if (task >= 0) ++goals;
    if (task < 0 && i + 1 < batch.size()) CHECK(batch.observation(i + 1)[0] == static_cast<double>(layout.move(s, a)));
  }
  CHECK(goals > 0);
}

TEST_CASE_METHOD(MazeActors, "BehaviorActor: the fixed schedule uses theta = 0", "[actor]") {
  auto actor = make("fixed", 12, 13, true);
  const auto batch = run_batch(*actor, 500);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    CHECK(batch.behavior_policy[i] == kInitialPolicy);
    CHECK(batch.behavior_prob[i] == Approx(0.25).margin(1e-15));
  }
  CHECK(actor->current_policy() == kInitialPolicy);
}

TEST_CASE_METHOD(MazeActors, "BehaviorActor: parameters known, forgotten and changed in place", "[actor]") {
  auto actor = make("switching", 14, 15, false, 10);
  for (std::size_t k = 0; k < 4; ++k) CHECK_FALSE(actor->knows(k));
  auto batch = run_batch(*actor, 20);
  for (std::int32_t id : batch.behavior_policy) CHECK(id == kInitialPolicy);
  for (double p : batch.behavior_prob) CHECK(p == Approx(0.25).margin(1e-15));

  actor->set_params(2, theta[2].data(), 5);
  CHECK(actor->knows(2));
  batch = run_batch(*actor, 20);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    CHECK(batch.behavior_policy[i] == 2);
    CHECK(batch.param_version[i] == 5);
  }
  // θ is kept by pointer: a change between steps is what the next steps use.
  for (double& x : theta[2]) x = -x;
  batch = run_batch(*actor, 20);
  const auto initial = policy.initial_params();
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const double lp = policy.log_prob(theta[2].data(), batch.observation(i), batch.action(i));
    CHECK(batch.behavior_prob[i] == Approx(std::exp(lp)).epsilon(1e-12));
  }
  actor->forget_params(2);
  CHECK_FALSE(actor->knows(2));
  batch = run_batch(*actor, 20);
  for (std::int32_t id : batch.behavior_policy) CHECK(id == kInitialPolicy);
}

TEST_CASE_METHOD(MazeActors, "BehaviorActor: task:NAME follows that task once known", "[actor]") {
  auto actor = make("task:goal1", 16, 17, false);
  actor->set_params(0, theta[0].data(), 1);
  auto batch = run_batch(*actor, 30);
  for (std::int32_t id : batch.behavior_policy) CHECK(id == kInitialPolicy);
  actor->set_params(1, theta[1].data(), 2);
  batch = run_batch(*actor, 30);
  for (std::int32_t id : batch.behavior_policy) CHECK(id == 1);
}

TEST_CASE_METHOD(MazeActors, "BehaviorActor: a broken invariant throws in every build type", "[actor]") {
  auto actor = make("switching", 1, 2, false);
  CHECK_THROWS_AS(actor->set_params(theta.size(), theta[0].data(), 1), InvariantError);
  CHECK_THROWS_AS(actor->forget_params(theta.size()), InvariantError);
  TransitionBatch stale;
  actor->begin_batch(stale);
  actor->step(stale);
  TransitionBatch other;
  other.first_seq = 7;  // not begun at the actor's step
  CHECK_THROWS_AS(actor->step(other), InvariantError);
}
