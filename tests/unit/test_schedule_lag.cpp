// The lag-weighted switching schedule (schedule.hpp, BehaviorSchedule::lag_weight): slot
// probabilities against a dense reference, the draws against those probabilities, and the
// behavior probabilities the actor logs under it.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "chorus/actor.hpp"
#include "chorus/maze.hpp"
#include "chorus/random.hpp"
#include "chorus/schedule.hpp"
#include "chorus/transition.hpp"

using namespace chorus;

namespace {

const std::vector<std::string> kTasks = {"a", "b", "c"};

/// Reward of task `task` at step `t`: each task's own-window rate moves along its own curve.
double reward_of(std::size_t task, std::uint64_t t) {
  const double window = static_cast<double>(t / 10);
  switch (task) {
    case 0: return 0.5;                                        // flat: no progress
    case 1: return 0.01 * window;                              // steady progress
    default: return (t % 3 == 0 ? 1.0 : 0.0) * (1 + 0.001 * window);  // slow progress, aliased
  }
}

/// Dense reference of one task's lag: its own-window rates, in order, replayed through the
/// definition (progress = first change, then smoothed by 0.5; over the largest |rate|).
double reference_lag(const std::vector<double>& rates) {
  if (rates.size() < 2) return 0.0;
  double progress = std::fabs(rates[1] - rates[0]);
  for (std::size_t i = 2; i < rates.size(); ++i) progress += 0.5 * (std::fabs(rates[i] - rates[i - 1]) - progress);
  double scale = 0;
  for (double r : rates) scale = std::max(scale, std::fabs(r));
  return scale > 0 ? progress / scale : 0.0;
}

/// The reference probabilities (1 − W)/K + W g_k / Σ g over the known tasks.
std::vector<double> reference_probabilities(const std::vector<double>& lags, const std::vector<bool>& known, double w) {
  double total = 0;
  double count = 0;
  for (std::size_t k = 0; k < lags.size(); ++k)
    if (known[k]) total += lags[k], count += 1;
  std::vector<double> p(lags.size(), 0.0);
  for (std::size_t k = 0; k < lags.size(); ++k)
    if (known[k]) p[k] = total > 0 ? (1 - w) / count + w * lags[k] / total : 1 / count;
  return p;
}

}  // namespace

TEST_CASE("lag weight: parse range, and 0 is the plain round robin", "[schedule]") {
  CHECK(BehaviorSchedule::parse("switching", 10, 0.7).lag_weight == 0.7);
  for (double bad : {-0.1, 1.01, std::nan("")}) CHECK_THROWS_AS(BehaviorSchedule::parse("switching", 10, bad), InputError);
  ScheduleCursor plain(BehaviorSchedule::parse("switching", 10, 0.0), kTasks, 5);
  const std::vector<bool> all(3, true);
  for (std::uint64_t t = 0; t < 300; ++t) {
    CHECK(plain.policy_at(t, all) == static_cast<std::int32_t>((t / 10) % 3));
    const double r[3] = {1, 1, 1};
    plain.observe(r);
  }
}

TEST_CASE("lag weight: slot probabilities follow the dense reference, the draws follow them", "[schedule]") {
  const double w = GENERATE(0.5, 1.0);
  const std::vector<bool> known = {true, true, true};
  ScheduleCursor cursor(BehaviorSchedule::parse("switching", 10, w), kTasks, 11);
  std::vector<std::vector<double>> rates(3);
  std::vector<double> window_sum(3, 0.0);
  std::vector<std::size_t> counts(3, 0);
  double expected_counts[3] = {0, 0, 0};
  std::int32_t previous = kInitialPolicy;
  const std::uint64_t steps = 40000;
  for (std::uint64_t t = 0; t < steps; ++t) {
    if (t % 10 == 0) {
      if (previous >= 0) rates[static_cast<std::size_t>(previous)].push_back(window_sum[static_cast<std::size_t>(previous)] / 10);
      // The window just ended is closed when the next slot is chosen; the draw used these.
      const std::int32_t chosen = cursor.policy_at(t, known);
      std::vector<double> lags(3);
      for (std::size_t k = 0; k < 3; ++k) {
        lags[k] = reference_lag(rates[k]);
        CHECK(cursor.lag(k) == Approx(lags[k]).margin(1e-12));
      }
      const bool all_measured = std::all_of(rates.begin(), rates.end(), [](const auto& r) { return r.size() >= 2; });
      const std::vector<double> reference = reference_probabilities(lags, known, w);
      const std::vector<double> p = cursor.slot_probabilities(known);
      for (std::size_t k = 0; k < 3; ++k) CHECK(p[k] == Approx(reference[k]).margin(1e-12));
      if (!all_measured) {
        // The first two windows of every task go round robin.
        CHECK(chosen == static_cast<std::int32_t>((t / 10) % 3));
      } else {
        ++counts[static_cast<std::size_t>(chosen)];
        for (std::size_t k = 0; k < 3; ++k) expected_counts[k] += reference[k];
      }
      std::fill(window_sum.begin(), window_sum.end(), 0.0);
      previous = chosen;
    }
    REQUIRE(cursor.policy_at(t, known) == previous);
    const double r[3] = {reward_of(0, t), reward_of(1, t), reward_of(2, t)};
    window_sum[static_cast<std::size_t>(previous)] += r[previous];
    cursor.observe(r);
  }
  // The draws: each task's count within 4 standard deviations of the sum of its probabilities.
  double slots = 0;
  for (std::size_t k = 0; k < 3; ++k) slots += static_cast<double>(counts[k]);
  for (std::size_t k = 0; k < 3; ++k) {
    INFO("task " << k << " w " << w);
    const double mean = expected_counts[k], sd = std::sqrt(std::max(mean * (1 - mean / slots), 1.0));
    CHECK(std::fabs(static_cast<double>(counts[k]) - mean) < 4 * sd);
  }
  // The flat task has no progress: with W = 1 it gets no drawn slot, with W = 0.5 about a sixth.
  if (w == 1.0) CHECK(counts[0] == 0);
  if (w == 0.5) CHECK(static_cast<double>(counts[0]) / slots == Approx(1.0 / 6).margin(0.03));
}

TEST_CASE("lag weight: only known tasks, and the logged behavior probabilities stay exact", "[schedule][actor]") {
  const MazeLayout layout = MazeLayout::load(std::string(CHORUS_SOURCE_DIR) + "/deploy/envs/kimura24.maze");
  TabularSoftmaxPolicy policy{layout.num_states(), 4};
  std::vector<std::vector<double>> theta(layout.num_tasks, std::vector<double>(policy.num_params()));
  Rng rng(77);
  for (auto& t : theta)
    for (double& x : t) x = 1.5 * rng.normal();
  BehaviorActor actor(std::make_unique<MazeEnvironment>(layout, 3), policy, BehaviorSchedule::parse("switching", 25, 0.9),
                      4);
  for (std::size_t k = 0; k < theta.size(); ++k)
    if (k != 2) actor.set_params(k, theta[k].data(), static_cast<std::uint32_t>(k + 1));
  TransitionBatch batch;
  actor.begin_batch(batch);
  std::vector<std::size_t> slots(theta.size(), 0);
  for (int i = 0; i < 20000; ++i) actor.step(batch);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const std::int32_t id = batch.behavior_policy[i];
    REQUIRE(id >= 0);
    REQUIRE(id != 2);  // never the task without parameters
    if (i % 25 == 0) ++slots[static_cast<std::size_t>(id)];
    double probs[4];
    policy.probabilities(theta[static_cast<std::size_t>(id)].data(), static_cast<std::size_t>(batch.observation(i)[0]),
                         probs);
    INFO("step " << i);
    REQUIRE(batch.behavior_prob[i] == Approx(probs[static_cast<std::size_t>(batch.action(i)[0])]).epsilon(1e-12));
    REQUIRE(batch.param_version[i] == static_cast<std::uint32_t>(id + 1));
  }
  CHECK(slots[0] + slots[1] + slots[3] == 800);
  // Drawn, not rotated: some slot repeats its predecessor's task.
  bool repeated = false;
  for (std::size_t i = 25; i < batch.size(); i += 25) repeated = repeated || batch.behavior_policy[i] == batch.behavior_policy[i - 25];
  CHECK(repeated);
}

TEST_CASE("lag signal policy: how far each task's parameters move in its own windows", "[schedule]") {
  CHECK(BehaviorSchedule::parse("switching", 10, 0.5, "policy").lag_signal == BehaviorSchedule::LagSignal::kPolicy);
  CHECK_THROWS_AS(BehaviorSchedule::parse("switching", 10, 0.5, "progress"), InputError);
  ScheduleCursor cursor(BehaviorSchedule::parse("switching", 10, 0.8, "policy"), kTasks, 3);
  const std::vector<bool> known(3, true);
  std::vector<std::vector<double>> theta(3, std::vector<double>(2, 0.0));
  const double* params[3] = {theta[0].data(), theta[1].data(), theta[2].data()};
  // Task k's parameters move by speed[k] per step (task 2 not at all), whoever acts.
  const double speed[3] = {0.01, 0.03, 0.0};
  std::vector<double> reference(3, 0.0);
  std::vector<int> windows(3, 0);
  std::vector<double> start(3, 0.0);
  std::int32_t acting = kInitialPolicy;
  for (std::uint64_t t = 0; t < 3000; ++t) {
    const std::int32_t chosen = cursor.policy_at(t, known, params, 2);
    if (t % 10 == 0) {
      if (acting >= 0) {
        const auto a = static_cast<std::size_t>(acting);
        const double change = (std::fabs(theta[a][0] - start[a]) + std::fabs(theta[a][1] + start[a])) / 10;
        reference[a] = windows[a] == 0 ? change : reference[a] + 0.5 * (change - reference[a]);
        ++windows[a];
      }
      for (std::size_t k = 0; k < 3; ++k) CHECK(cursor.lag(k) == Approx(reference[k]).margin(1e-12));
      if (t < 30) CHECK(chosen == static_cast<std::int32_t>(t / 10));  // one round-robin cycle first
      acting = chosen;
      start[static_cast<std::size_t>(acting)] = theta[static_cast<std::size_t>(acting)][0];
    }
    const double r[3] = {0, 0, 0};
    cursor.observe(r);
    for (std::size_t k = 0; k < 3; ++k) {
      theta[k][0] += speed[k];
      theta[k][1] -= speed[k];
    }
  }
  // The reference: both parameters move speed[k] per step, so the lag is 2 · speed[k].
  CHECK(cursor.lag(0) == Approx(0.02));
  CHECK(cursor.lag(1) == Approx(0.06));
  CHECK(cursor.lag(2) == 0.0);
  const std::vector<double> p = cursor.slot_probabilities(known);
  CHECK(p[0] == Approx(0.2 / 3 + 0.8 * 0.25));
  CHECK(p[1] == Approx(0.2 / 3 + 0.8 * 0.75));
  CHECK(p[2] == Approx(0.2 / 3));
}
