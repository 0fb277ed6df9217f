// LinearSoftmaxPolicy (linear_policy.hpp): probabilities against a dense softmax reference,
// eligibilities against finite differences of ln π, the draw's frequencies and critic features
// (the policy of a Python Box observation with Discrete actions).
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "chorus/linear_policy.hpp"
#include "chorus/random.hpp"
#include "policy_test_support.hpp"

using chorus::LinearSoftmaxPolicy;
using chorus::Rng;
using chorus::SparseGradient;
using chorus::test::dense;
using chorus::test::random_theta;

namespace {

/// Dense reference: π(· | obs) = softmax over a of Σ_k θ[a (D+1) + k] x_k, x = (obs, 1).
std::vector<double> reference_probs(const std::vector<double>& theta, const std::vector<double>& obs, std::size_t actions) {
  const std::size_t k_count = obs.size() + 1;
  std::vector<double> z(actions, 0.0);
  double total = 0.0;
  for (std::size_t a = 0; a < actions; ++a) {
    for (std::size_t k = 0; k < obs.size(); ++k) z[a] += theta[a * k_count + k] * obs[k];
    z[a] += theta[a * k_count + obs.size()];
    z[a] = std::exp(z[a]);
    total += z[a];
  }
  for (double& p : z) p /= total;
  return z;
}

std::vector<double> random_obs(Rng& rng, std::size_t dim) {
  std::vector<double> obs(dim);
  for (double& x : obs) x = 4.0 * rng.uniform() - 2.0;
  return obs;
}

}  // namespace

TEST_CASE("linear softmax: probabilities equal the dense softmax of theta . x with x = obs and a bias 1", "[linear_policy]") {
  const LinearSoftmaxPolicy policy(3, 4);
  CHECK(policy.num_params() == 16);
  Rng rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const auto theta = random_theta(policy.num_params(), 100 + static_cast<std::uint64_t>(trial), trial < 40 ? 1.0 : 30.0);
    const auto obs = random_obs(rng, 3);
    const auto expected = reference_probs(theta, obs, 4);
    double probs[4];
    policy.probabilities(theta.data(), obs.data(), probs);
    for (std::size_t a = 0; a < 4; ++a) {
      const double action = static_cast<double>(a);
      CHECK(probs[a] == Approx(expected[a]).margin(1e-12));
      if (expected[a] > 1e-300) CHECK(policy.log_prob(theta.data(), obs.data(), &action) == Approx(std::log(expected[a])));
    }
  }
}

TEST_CASE("linear softmax: the eligibility equals finite differences of ln pi", "[linear_policy]") {
  const LinearSoftmaxPolicy policy(2, 3);
  SparseGradient g;
  g.reserve(policy.max_eligibility_nonzeros());
  Rng rng(9);
  const double h = 1e-6;
  for (int trial = 0; trial < 30; ++trial) {
    auto theta = random_theta(policy.num_params(), 200 + static_cast<std::uint64_t>(trial), 1.5);
    const auto obs = random_obs(rng, 2);
    const double action = static_cast<double>(trial % 3);
    const double log_p = policy.log_prob_and_eligibility(theta.data(), obs.data(), &action, g);
    CHECK(log_p == Approx(policy.log_prob(theta.data(), obs.data(), &action)));
    const auto analytic = dense(g, policy.num_params());
    for (std::size_t i = 0; i < theta.size(); ++i) {
      const double saved = theta[i];
      theta[i] = saved + h;
      const double up = policy.log_prob(theta.data(), obs.data(), &action);
      theta[i] = saved - h;
      const double down = policy.log_prob(theta.data(), obs.data(), &action);
      theta[i] = saved;
      CHECK(analytic[i] == Approx((up - down) / (2 * h)).margin(1e-7));
    }
  }
}

TEST_CASE("linear softmax: draws follow the probabilities and return their log", "[linear_policy]") {
  const LinearSoftmaxPolicy policy(2, 3);
  const auto theta = random_theta(policy.num_params(), 7, 1.0);
  const std::vector<double> obs{0.3, -0.8};
  const auto expected = reference_probs(theta, obs, 3);
  Rng rng(11);
  const int n = 200000;
  std::vector<int> counts(3, 0);
  for (int i = 0; i < n; ++i) {
    double action = -1;
    const double log_p = policy.sample(theta.data(), obs.data(), rng, &action);
    const auto a = static_cast<std::size_t>(action);
    REQUIRE(a < 3);
    CHECK(log_p == Approx(std::log(expected[a])));
    ++counts[a];
  }
  for (std::size_t a = 0; a < 3; ++a) {
    const double se = std::sqrt(expected[a] * (1 - expected[a]) / n);
    CHECK(std::abs(counts[a] / static_cast<double>(n) - expected[a]) < 5 * se);
  }
}

TEST_CASE("linear softmax: critic features are obs and a bias 1, and bad sizes are refused", "[linear_policy]") {
  const LinearSoftmaxPolicy policy(2, 2);
  SparseGradient f;
  f.reserve(policy.max_value_features());
  const double obs[2] = {0.25, -3.0};
  policy.value_features(obs, f);
  CHECK(dense(f, 3) == std::vector<double>{0.25, -3.0, 1.0});
  CHECK_THROWS_AS(LinearSoftmaxPolicy(0, 2), std::invalid_argument);
  CHECK_THROWS_AS(LinearSoftmaxPolicy(2, 65), std::invalid_argument);
}
