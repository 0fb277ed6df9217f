#include <catch2/catch.hpp>

#include "chorus/maze.hpp"
#include "chorus/registry.hpp"
#include "chorus/tabular.hpp"

using namespace chorus;

namespace {

/// A random 3-state, 2-action MDP with two reward channels.
TabularMdp random_mdp(Rng& rng) {
  TabularMdp mdp;
  mdp.num_states = 3;
  mdp.num_actions = 2;
  mdp.num_rewards = 2;
  mdp.outcomes.resize(6);
  mdp.rewards.resize(12);
  for (std::size_t sa = 0; sa < 6; ++sa) {
    double w[3], total = 0;
    for (double& x : w) total += (x = 0.05 + rng.uniform());
    for (std::size_t next = 0; next < 3; ++next) mdp.outcomes[sa].push_back({next, w[next] / total});
    for (std::size_t k = 0; k < 2; ++k) mdp.rewards[sa * 2 + k] = 10.0 * rng.uniform() - 3.0;
  }
  mdp.check();
  return mdp;
}

}  // namespace

TEST_CASE("optimal average reward equals the best deterministic policy (brute force)", "[tabular]") {
  Rng rng(99);
  for (int trial = 0; trial < 20; ++trial) {
    const TabularMdp mdp = random_mdp(rng);
    for (std::size_t k = 0; k < 2; ++k) {
      double best = -1e300;
      for (unsigned bits = 0; bits < 8; ++bits) {
        std::vector<double> pi(6, 0.0);
        for (std::size_t s = 0; s < 3; ++s) pi[s * 2 + ((bits >> s) & 1u)] = 1.0;
        best = std::max(best, average_reward(mdp, pi, k));
      }
      CHECK(optimal_average_reward(mdp, k) == Approx(best).epsilon(1e-9));
    }
  }
}

TEST_CASE("the maze's optimal goal rates bound every policy and beat shortest paths alone", "[maze]") {
  const MazeLayout layout = MazeLayout::load(default_maze_path());
  const TabularMdp mdp = maze_mdp(layout);
  const TabularSoftmaxPolicy policy(layout.num_states(), 4);
  Rng rng(5);
  for (std::size_t task = 0; task < layout.num_tasks; ++task) {
    const double best = optimal_goal_rate(layout, task);
    // Greedy on a random θ scaled up: near-deterministic policies, never above the optimum.
    for (int draw = 0; draw < 50; ++draw) {
      std::vector<double> theta(policy.num_params());
      for (double& x : theta) x = 20.0 * rng.normal();
      CHECK(exact_goal_rate(layout, mdp, softmax_table(policy, theta.data()), task) <= best + 1e-6);
    }
    CHECK(best > 0.0);
    CHECK(best <= 1000.0);
  }
  // goal2 (East at s4): walking only gives 1000 / E[dist + 1] = 166.7, while using task 3's goal
  // (North at s6) as a teleport from the far states does better.
  CHECK(optimal_goal_rate(layout, 2) > 1000.0 / 6.0 + 1.0);
}
