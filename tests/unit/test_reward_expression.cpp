// Reward expressions over raw signals (reward_expression.hpp): evaluation against dense
// references, the errors of a bad expression, the built-in tasks as expressions (bit for bit
// the environments' own rewards), a new reward channel on a batch, and the exact maze
// evaluation of an expression.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "chorus/maze.hpp"
#include "chorus/policy.hpp"
#include "chorus/random.hpp"
#include "chorus/registry.hpp"
#include "chorus/reward_expression.hpp"
#include "chorus/tabular.hpp"
#ifdef CHORUS_HAVE_BULLET
#include "chorus/crawler.hpp"
#endif

using namespace chorus;

namespace {

const std::string kMazePath = std::string(CHORUS_SOURCE_DIR) + "/deploy/envs/kimura24.maze";

std::string error_of(const std::string& text, const std::vector<std::string>& names) {
  try {
    RewardExpression expression(text, names);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("reward expressions evaluate like the same formula in C++ over random signals") {
  const std::vector<std::string> names{"a", "b", "c"};
  RewardExpression arithmetic("2 * a + b * b - c / 4", names);
  RewardExpression logic("(a > b && c <= 0.5) * 3 + (a == b)", names);
  RewardExpression select("a < 0.5 ? abs(b - c) : min(a, c) + sqrt(b)", names);
  Rng rng(17);
  int logic_ones = 0;
  for (int i = 0; i < 2000; ++i) {
    double s[3] = {rng.uniform(), rng.uniform(), rng.uniform()};
    if (i % 10 == 0) s[1] = s[0];  // exercise equality
    CHECK(arithmetic.evaluate(s) == Approx(2 * s[0] + s[1] * s[1] - s[2] / 4).epsilon(1e-15));
    const double expected_logic = ((s[0] > s[1] && s[2] <= 0.5) ? 3.0 : 0.0) + (s[0] == s[1] ? 1.0 : 0.0);
    CHECK(logic.evaluate(s) == expected_logic);
    logic_ones += expected_logic > 0 ? 1 : 0;
    const double expected_select = s[0] < 0.5 ? std::abs(s[1] - s[2]) : std::min(s[0], s[2]) + std::sqrt(s[1]);
    CHECK(select.evaluate(s) == Approx(expected_select).epsilon(1e-15));
  }
  CHECK(logic_ones > 100);  // both branches of the comparison were taken
  CHECK(logic_ones < 1900);
}

TEST_CASE("a bad reward expression names the position and the unknown signal") {
  const std::vector<std::string> names{"state", "action"};
  const std::string unknown = error_of("100 * (stat == 3)", names);
  CHECK(unknown.find("unknown signal 'stat'") != std::string::npos);
  CHECK(unknown.find("at position 7") != std::string::npos);
  CHECK(unknown.find("signals: state, action") != std::string::npos);
  const std::string syntax = error_of("state == (3", names);
  CHECK(syntax.find("reward expression 'state == (3'") != std::string::npos);
  CHECK(syntax.find("position") != std::string::npos);
  CHECK(error_of("state * 2 + action", names).empty());
}

TEST_CASE("maze tasks as expressions give bit for bit the environment's rewards") {
  const MazeLayout layout = MazeLayout::load(kMazePath);
  MazeEnvironment env(layout, 5);
  std::vector<RewardExpression> tasks;
  const std::vector<TaskExpression> expressions = task_expressions("maze", layout.text);
  REQUIRE(expressions.size() == env.shape().reward_names.size());
  for (std::size_t k = 0; k < expressions.size(); ++k) {
    CHECK(expressions[k].name == env.shape().reward_names[k]);
    tasks.emplace_back(expressions[k].expression, env.shape().signal_names);
  }
  Rng rng(9);
  std::vector<double> rewards(tasks.size());
  std::size_t goals = 0;
  for (int t = 0; t < 50000; ++t) {
    const double action = static_cast<double>(rng.uniform_int(4));
    const std::size_t before = env.state();
    env.step(&action, rewards.data());
    const double* signals = env.signals();
    REQUIRE(signals[0] == static_cast<double>(before));
    REQUIRE(signals[1] == action);
    REQUIRE(signals[2] == static_cast<double>(env.state()));
    for (std::size_t k = 0; k < tasks.size(); ++k) REQUIRE(tasks[k].evaluate(signals) == rewards[k]);
    goals += signals[3] >= 0 ? 1 : 0;
  }
  CHECK(goals > 100);  // the goal events fired, so the non-zero branch was compared too
}

TEST_CASE("a reward channel appended from the signals matches a hand computation") {
  TransitionBatch batch;
  batch.observation_dim = 1;
  batch.action_dim = 1;
  batch.num_rewards = 2;
  batch.num_signals = 2;
  for (int i = 0; i < 4; ++i) {
    batch.observations.push_back(i);
    batch.actions.push_back(0);
    batch.behavior_prob.push_back(0.25);
    batch.behavior_policy.push_back(-1);
    batch.param_version.push_back(0);
    batch.rewards.insert(batch.rewards.end(), {10.0 * i, -1.0 * i});
    batch.signals.insert(batch.signals.end(), {1.0 * i, 2.0});
  }
  RewardExpression reward("x * y + 1", {"x", "y"});
  REQUIRE(append_reward_channel(batch, reward));
  CHECK(batch.num_rewards == 3);
  CHECK(batch.rewards == std::vector<double>{0, 0, 1, 10, -1, 3, 20, -2, 5, 30, -3, 7});
  TransitionBatch without = batch;
  without.num_signals = 0;
  without.signals.clear();
  CHECK_FALSE(append_reward_channel(without, reward));
  CHECK(without.num_rewards == 3);
}

TEST_CASE("the exact maze evaluation of an expression equals the goal rate and the stationary distribution") {
  const MazeLayout layout = MazeLayout::load(kMazePath);
  const TabularMdp mdp = maze_mdp(layout);
  TabularSoftmaxPolicy policy(layout.num_states(), 4);
  std::vector<double> theta(policy.num_params());
  Rng rng(3);
  for (double& v : theta) v = 2.0 * rng.uniform() - 1.0;
  const std::vector<double> pi = softmax_table(policy, theta.data());
  const std::vector<TaskExpression> builtin = task_expressions("maze", layout.text);
  EvalOptions options;
  for (std::size_t k = 0; k < builtin.size(); ++k) {
    auto evaluator = make_reward_evaluator("maze", layout.text, policy, options,
                                           RewardExpression(builtin[k].expression, maze_signal_names()));
    CHECK(evaluator->metric() == "exact_avg_reward");
    // goals per 1000 steps = 1000 * average reward / kGoalReward
    CHECK(evaluator->evaluate(0, theta.data()) * 1000.0 / kGoalReward ==
          Approx(exact_goal_rate(layout, mdp, pi, k)).epsilon(1e-6));  // the evaluator's restart: 1e-9 per step
    CHECK(evaluator->best_possible(0) * 1000.0 / kGoalReward == Approx(optimal_goal_rate(layout, k)).epsilon(1e-9));
  }
  // A reward on the next state: its long-run average is the stationary probability of that state.
  const std::vector<double> d = stationary_distribution(mdp, pi);
  for (std::size_t s : {0u, 7u, 23u}) {
    auto evaluator = make_reward_evaluator("maze", layout.text, policy, options,
                                           RewardExpression("next_state == " + std::to_string(s), maze_signal_names()));
    CHECK(evaluator->evaluate(0, theta.data()) == Approx(d[s]).epsilon(1e-6));
  }
  // A policy so deterministic that the chain is numerically reducible: pushing east in the dead
  // end 17 (no teleport) is kept for ever once reached, and is reached from everywhere.
  std::vector<double> stuck(policy.num_params(), 0.0);
  stuck[17 * 4 + 1] = 800.0;  // π(E | 17) = 1 exactly in double precision
  auto pushing = make_reward_evaluator("maze", layout.text, policy, options,
                                       RewardExpression("100 * (state == 17 && action == 1)", maze_signal_names()));
  CHECK(pushing->evaluate(0, stuck.data()) == Approx(100.0).epsilon(1e-6));
  CHECK(pushing->best_possible(0) == Approx(100.0).epsilon(1e-9));
}

#ifdef CHORUS_HAVE_BULLET
TEST_CASE("crawler tasks as expressions give bit for bit the environment's rewards") {
  CrawlerEnvironment env(CrawlerConfig{}, 4);
  std::vector<RewardExpression> tasks;
  for (const TaskExpression& task : task_expressions("crawler", env.config_text()))
    tasks.emplace_back(task.expression, env.shape().signal_names);
  REQUIRE(tasks.size() == 2);
  RewardExpression moved("abs(dx) > 0", env.shape().signal_names);
  Rng rng(2);
  double rewards[2];
  int moving = 0;
  for (int t = 0; t < 200; ++t) {
    const double action[2] = {rng.uniform(), rng.uniform()};
    const std::array<double, 2> before = env.joint_angles();
    env.step(action, rewards);
    const double* signals = env.signals();
    REQUIRE(tasks[0].evaluate(signals) == rewards[0]);
    REQUIRE(tasks[1].evaluate(signals) == rewards[1]);
    REQUIRE(signals[3] == before[0]);
    REQUIRE(signals[5] == env.joint_angles()[0]);
    REQUIRE(signals[8] == (env.touching() ? 1.0 : 0.0));
    moving += moved.evaluate(signals) > 0 ? 1 : 0;
  }
  CHECK(moving > 0);
}

TEST_CASE("crawler rollouts of an expression equal the built-in task's for the same reward") {
  const std::string text = CrawlerConfig{}.to_yaml();
  const auto policy = make_policy("crawler", text);
  std::vector<double> theta(policy->num_params());
  Rng rng(8);
  for (double& v : theta) v = 0.5 * rng.uniform() - 0.25;
  EvalOptions options;
  options.rollout_steps = 60;
  options.seed = 11;
  auto builtin = make_evaluator("crawler", text, *policy, options);
  auto forward = make_reward_evaluator("crawler", text, *policy, options, RewardExpression("dx", crawler_signal_names()));
  auto frugal = make_reward_evaluator("crawler", text, *policy, options,
                                      RewardExpression("dx - 0.01 * effort", crawler_signal_names()));
  CHECK(forward->metric() == "avg_reward");
  CHECK(forward->evaluate(0, theta.data()) == builtin->evaluate(0, theta.data()));
  CHECK(frugal->evaluate(0, theta.data()) < forward->evaluate(0, theta.data()));  // effort > 0 costs
}
#endif
