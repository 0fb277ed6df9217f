// Exact evaluation of finite MDPs (tabular.hpp): stationary distribution, average reward,
// discounted values and their gradients, and the maze's exact goal rate against simulation.
#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "chorus/maze.hpp"
#include "chorus/policy.hpp"
#include "chorus/random.hpp"
#include "chorus/tabular.hpp"

using namespace chorus;

namespace {

const std::string kMazePath = std::string(CHORUS_SOURCE_DIR) + "/deploy/envs/kimura24.maze";

/// An MDP where each (s, a) reaches `fanout` random states with random probabilities.
TabularMdp sparse_random_mdp(std::size_t S, std::size_t A, std::size_t K, std::size_t fanout, std::uint64_t seed) {
  Rng rng(seed);
  TabularMdp m;
  m.num_states = S;
  m.num_actions = A;
  m.num_rewards = K;
  m.outcomes.resize(S * A);
  for (std::size_t sa = 0; sa < S * A; ++sa) {
    double sum = 0.0;
    std::vector<double> w(fanout);
    for (double& x : w) sum += (x = 0.1 + rng.uniform());
    // The first outcome goes to the next state in a cycle, so every chain is irreducible.
    for (std::size_t j = 0; j < fanout; ++j) {
      const std::size_t next = j == 0 ? (sa / A + 1) % S : rng.uniform_int(S);
      m.outcomes[sa].push_back({next, w[j] / sum});
    }
  }
  m.rewards.resize(S * A * K);
  for (double& r : m.rewards) r = 4.0 * rng.uniform() - 1.0;
  m.check();
  return m;
}

std::vector<double> random_theta(std::size_t n, std::uint64_t seed, double scale) {
  Rng rng(seed);
  std::vector<double> theta(n);
  for (double& t : theta) t = scale * rng.normal();
  return theta;
}

/// Row s of P^π applied on the left: (d P)(s') = Σ_s d(s) Σ_a π(a|s) T(s, a, s').
std::vector<double> left_multiply(const TabularMdp& m, const std::vector<double>& pi, const std::vector<double>& d) {
  std::vector<double> out(m.num_states, 0.0);
  for (std::size_t s = 0; s < m.num_states; ++s)
    for (std::size_t a = 0; a < m.num_actions; ++a)
      for (const auto& o : m.outcomes[s * m.num_actions + a])
        out[o.next_state] += d[s] * pi[s * m.num_actions + a] * o.probability;
  return out;
}

void check_stationary(const TabularMdp& m, const std::vector<double>& pi) {
  const auto d = stationary_distribution(m, pi);
  REQUIRE(d.size() == m.num_states);
  double sum = 0.0;
  for (double x : d) {
    CHECK(x >= 0.0);
    sum += x;
  }
  CHECK(sum == Approx(1.0).epsilon(1e-12));
  const auto dp = left_multiply(m, pi, d);
  for (std::size_t s = 0; s < m.num_states; ++s) CHECK(dp[s] == Approx(d[s]).margin(1e-13));
}

/// Mean and standard error from batch means.
struct BatchStats {
  double mean, se;
};
BatchStats batch_stats(const std::vector<double>& x) {
  const double n = static_cast<double>(x.size());
  double m = 0.0, v = 0.0;
  for (double y : x) m += y;
  m /= n;
  for (double y : x) v += (y - m) * (y - m);
  return {m, std::sqrt(v / (n - 1) / n)};
}

}  // namespace

TEST_CASE("TabularMdp::check rejects inconsistent models", "[tabular]") {
  TabularMdp m = sparse_random_mdp(3, 2, 1, 2, 1);
  CHECK_NOTHROW(m.check());
  TabularMdp short_rewards = m;
  short_rewards.rewards.pop_back();
  CHECK_THROWS_AS(short_rewards.check(), InvariantError);
  TabularMdp short_outcomes = m;
  short_outcomes.outcomes.pop_back();
  CHECK_THROWS_AS(short_outcomes.check(), InvariantError);
  TabularMdp not_one = m;
  not_one.outcomes[3][0].probability += 0.01;
  CHECK_THROWS_AS(not_one.check(), InvariantError);
  TabularMdp bad_state = m;
  bad_state.outcomes[0][0].next_state = 3;
  CHECK_THROWS_AS(bad_state.check(), InvariantError);
}

TEST_CASE("softmax_table holds the policy's probabilities", "[tabular]") {
  TabularSoftmaxPolicy policy(4, 3);
  const auto theta = random_theta(policy.num_params(), 5, 2.0);
  const auto pi = softmax_table(policy, theta.data());
  REQUIRE(pi.size() == 12);
  for (std::size_t s = 0; s < 4; ++s) {
    double p[3];
    policy.probabilities(theta.data(), s, p);
    for (std::size_t a = 0; a < 3; ++a) CHECK(pi[s * 3 + a] == p[a]);
  }
}

TEST_CASE("stationary_distribution: d P = d and sums to 1", "[tabular]") {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const TabularMdp m = sparse_random_mdp(6, 3, 1, 3, seed);
    TabularSoftmaxPolicy policy(6, 3);
    const auto theta = random_theta(policy.num_params(), 100 + seed, 1.5);
    check_stationary(m, softmax_table(policy, theta.data()));
  }
  const MazeLayout layout = MazeLayout::load(kMazePath);
  const TabularMdp maze = maze_mdp(layout);
  TabularSoftmaxPolicy policy(layout.num_states(), 4);
  check_stationary(maze, softmax_table(policy, policy.initial_params().data()));
  const auto theta = random_theta(policy.num_params(), 9, 2.0);
  check_stationary(maze, softmax_table(policy, theta.data()));
}

TEST_CASE("average_reward and discounted_values on a chain solved by hand", "[tabular]") {
  // Two states that alternate deterministically; r(s0) = 1, r(s1) = 3 on channel 0, and the
  // negatives on channel 1. Average reward 2; V(s0) = (1 + 3γ) / (1 - γ²).
  TabularMdp m;
  m.num_states = 2;
  m.num_actions = 1;
  m.num_rewards = 2;
  m.outcomes = {{{1, 1.0}}, {{0, 1.0}}};
  m.rewards = {1.0, -1.0, 3.0, -3.0};
  m.check();
  const std::vector<double> pi = {1.0, 1.0};
  const auto d = stationary_distribution(m, pi);
  CHECK(d[0] == Approx(0.5).epsilon(1e-12));
  CHECK(d[1] == Approx(0.5).epsilon(1e-12));
  CHECK(average_reward(m, pi, 0) == Approx(2.0).epsilon(1e-12));
  CHECK(average_reward(m, pi, 1) == Approx(-2.0).epsilon(1e-12));
  const double g = 0.9;
  const auto v = discounted_values(m, pi, 0, g);
  CHECK(v[0] == Approx((1 + 3 * g) / (1 - g * g)).epsilon(1e-12));
  CHECK(v[1] == Approx((3 + 1 * g) / (1 - g * g)).epsilon(1e-12));
  const auto v1 = discounted_values(m, pi, 1, g);
  CHECK(v1[0] == Approx(-v[0]).epsilon(1e-12));
}

TEST_CASE("average_reward is the stationary mean of the expected reward", "[tabular]") {
  const TabularMdp m = sparse_random_mdp(5, 3, 2, 2, 17);
  TabularSoftmaxPolicy policy(5, 3);
  const auto theta = random_theta(policy.num_params(), 18, 1.0);
  const auto pi = softmax_table(policy, theta.data());
  const auto d = stationary_distribution(m, pi);
  for (std::size_t k = 0; k < 2; ++k) {
    double expected = 0.0;
    for (std::size_t s = 0; s < 5; ++s)
      for (std::size_t a = 0; a < 3; ++a) expected += d[s] * pi[s * 3 + a] * m.rewards[(s * 3 + a) * 2 + k];
    CHECK(average_reward(m, pi, k) == Approx(expected).epsilon(1e-12));
  }
}

TEST_CASE("discounted_values satisfy the Bellman equation", "[tabular]") {
  for (double gamma : {0.0, 0.5, 0.9, 0.99}) {
    const TabularMdp m = sparse_random_mdp(7, 4, 3, 3, 23);
    TabularSoftmaxPolicy policy(7, 4);
    const auto theta = random_theta(policy.num_params(), 24, 1.0);
    const auto pi = softmax_table(policy, theta.data());
    for (std::size_t k = 0; k < 3; ++k) {
      const auto v = discounted_values(m, pi, k, gamma);
      REQUIRE(v.size() == 7);
      double vmax = 0.0;
      for (double x : v) vmax = std::max(vmax, std::abs(x));
      for (std::size_t s = 0; s < 7; ++s) {
        double rhs = 0.0;
        for (std::size_t a = 0; a < 4; ++a) {
          double q = m.rewards[(s * 4 + a) * 3 + k];
          for (const auto& o : m.outcomes[s * 4 + a]) q += gamma * o.probability * v[o.next_state];
          rhs += pi[s * 4 + a] * q;
        }
        INFO("gamma " << gamma << " channel " << k << " state " << s);
        CHECK(std::abs(v[s] - rhs) < 1e-12 * (1.0 + vmax));
      }
    }
  }
}

TEST_CASE("value_gradients equal central differences of discounted_values", "[tabular]") {
  const std::size_t S = 4, A = 3, K = 2;
  const TabularMdp m = sparse_random_mdp(S, A, K, 3, 31);
  TabularSoftmaxPolicy policy(S, A);
  auto theta = random_theta(policy.num_params(), 32, 1.0);
  const double gamma = 0.9, h = 1e-5;
  for (std::size_t k = 0; k < K; ++k) {
    const auto g = value_gradients(m, policy, theta.data(), k, gamma);
    REQUIRE(g.size() == S);
    const auto v = discounted_values(m, softmax_table(policy, theta.data()), k, gamma);
    double vmax = 0.0;
    for (double x : v) vmax = std::max(vmax, std::abs(x));
    // Rounding of the difference quotient ~ eps vmax / h; truncation ~ h² |V'''| (V is smooth,
    // with derivatives of order vmax): both well below the tolerance.
    const double tol = 1e-6 * (1.0 + vmax);
    double gmax = 0.0;
    for (std::size_t i = 0; i < policy.num_params(); ++i) {
      const double saved = theta[i];
      theta[i] = saved + h;
      const auto up = discounted_values(m, softmax_table(policy, theta.data()), k, gamma);
      theta[i] = saved - h;
      const auto down = discounted_values(m, softmax_table(policy, theta.data()), k, gamma);
      theta[i] = saved;
      for (std::size_t s = 0; s < S; ++s) {
        REQUIRE(g[s].size() == policy.num_params());
        const double fd = (up[s] - down[s]) / (2 * h);
        INFO("channel " << k << " start " << s << " param " << i);
        CHECK(std::abs(g[s][i] - fd) < tol);
        gmax = std::max(gmax, std::abs(fd));
      }
    }
    CHECK(gmax > 0.1);  // a non-trivial gradient was checked
  }
}

TEST_CASE("exact goal rate of the maze agrees with a long simulation", "[tabular][maze][slow]") {
  const MazeLayout layout = MazeLayout::load(kMazePath);
  const TabularMdp mdp = maze_mdp(layout);
  TabularSoftmaxPolicy policy(layout.num_states(), 4);
  const auto theta = random_theta(policy.num_params(), 4242, 1.0);
  const auto pi = softmax_table(policy, theta.data());
  const std::size_t T = layout.num_tasks;

  MazeEnvironment env(layout, 1);
  Rng rng(2);
  const int batches = 100, per_batch = 20000;
  std::vector<std::vector<double>> rate(T, std::vector<double>(batches, 0.0));
  std::vector<double> rewards(T);
  for (int b = 0; b < batches; ++b) {
    for (int t = 0; t < per_batch; ++t) {
      double action = 0.0;
      policy.sample(theta.data(), env.observation(), rng, &action);
      env.step(&action, rewards.data());
      for (std::size_t k = 0; k < T; ++k) rate[k][b] += rewards[k] == kGoalReward;
    }
    for (std::size_t k = 0; k < T; ++k) rate[k][b] *= 1000.0 / per_batch;  // goals per 1000 steps
  }
  for (std::size_t k = 0; k < T; ++k) {
    const double exact = exact_goal_rate(layout, mdp, pi, k);
    const BatchStats sim = batch_stats(rate[k]);
    INFO("task " << k << ": exact " << exact << " simulated " << sim.mean << " +- " << sim.se);
    CHECK(exact > 0.0);
    CHECK(std::abs(sim.mean - exact) < 5.0 * sim.se);
    CHECK(sim.se < 0.05 * exact);  // precise enough to mean something
    // The goal reward is the only reward: average reward = rate / 1000 * kGoalReward.
    CHECK(average_reward(mdp, pi, k) == Approx(exact / 1000.0 * kGoalReward).epsilon(1e-9));
  }
}
