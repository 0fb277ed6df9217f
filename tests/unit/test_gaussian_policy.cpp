// GaussianPolicy and FeatureMap (gaussian_policy.hpp): features, densities, eligibilities
// against finite differences, numerical range, and a learner fed extreme values.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include "policy_test_support.hpp"
#include "chorus/gaussian_policy.hpp"
#include "chorus/learner.hpp"
#include "chorus/random.hpp"

using chorus::ActiveFeatures;
using chorus::FeatureKind;
using chorus::FeatureMap;
using chorus::GaussianPolicy;
using chorus::Rng;
using chorus::SparseGradient;

using chorus::test::dense;
using chorus::test::random_theta;

namespace {

constexpr double kHalfLogTwoPi = 0.91893853320467274178;

std::array<double, 3> random_obs(Rng& rng) { return {rng.uniform(), rng.uniform(), rng.uniform() < 0.5 ? 0.0 : 1.0}; }

}  // namespace

TEST_CASE("broad features are (phi, 1 - phi) and skip zeros", "[gaussian]") {
  const FeatureMap map(FeatureKind::kBroad);
  CHECK(map.dim() == 6);
  ActiveFeatures f;
  const double obs[3] = {0.25, 0.5, 1.0};
  map.compute(obs, f);
  std::vector<double> x(6, 0.0);
  for (std::size_t i = 0; i < f.count; ++i) x[f.index[i]] = f.value[i];
  CHECK(f.count == 5);  // 1 − φ3 = 0 is left out
  CHECK(x == std::vector<double>{0.25, 0.5, 1.0, 0.75, 0.5, 0.0});
}

TEST_CASE("grid features are one box of 8 x 8 x 2", "[gaussian]") {
  const FeatureMap map(FeatureKind::kGrid);
  CHECK(map.dim() == 128);
  ActiveFeatures f;
  const auto box = [&](double a, double b, double t) {
    const double obs[3] = {a, b, t};
    map.compute(obs, f);
    REQUIRE(f.count == 1);
    CHECK(f.value[0] == 1.0);
    return f.index[0];
  };
  CHECK(box(0.0, 0.0, 0.0) == 0);
  CHECK(box(0.0, 0.0, 1.0) == 1);
  CHECK(box(0.0, 0.13, 0.0) == 2);    // φ2 in box 1
  CHECK(box(0.99, 0.0, 1.0) == 113);  // (7 * 8 + 0) * 2 + 1
  CHECK(box(1.0, 1.0, 1.0) == 127);   // φ = 1 falls in the last box
  CHECK(box(0.5, 0.5, 0.0) == (4 * 8 + 4) * 2);
}

TEST_CASE("parameter layout and the initial policy", "[gaussian]") {
  const GaussianPolicy broad(FeatureKind::kBroad);
  const GaussianPolicy grid(FeatureKind::kGrid);
  CHECK(broad.num_params() == 14);
  CHECK(grid.num_params() == 258);
  CHECK(broad.max_eligibility_nonzeros() == 14);
  CHECK(grid.max_eligibility_nonzeros() == 4);
  CHECK(broad.mean_param(1, 2) == 8);
  CHECK(broad.sigma_param(1) == 13);
  const std::vector<double> theta(broad.num_params(), 0.0);
  const double obs[3] = {0.3, 0.7, 1.0};
  double mean[2], sigma[2];
  broad.mean_and_sigma(theta.data(), obs, mean, sigma);
  CHECK(mean[0] == 0.5);
  CHECK(mean[1] == 0.5);
  CHECK(sigma[0] == 0.5);
  CHECK(sigma[1] == 0.5);
  // ln N(a; 0.5, 0.5²) per dimension, by hand.
  const double action[2] = {0.9, -0.1};
  const double expected = (-0.5 * 0.8 * 0.8 - std::log(0.5) - kHalfLogTwoPi) +
                          (-0.5 * 1.2 * 1.2 - std::log(0.5) - kHalfLogTwoPi);
  CHECK(broad.log_prob(theta.data(), obs, action) == Approx(expected).epsilon(1e-14));
}

TEST_CASE("eligibility matches finite differences of ln pi for mean and sigma parameters", "[gaussian]") {
  for (const FeatureKind kind : {FeatureKind::kBroad, FeatureKind::kGrid}) {
    const GaussianPolicy policy(kind);
    const std::size_t n = policy.num_params();
    Rng rng(11);
    SparseGradient g;
    g.reserve(policy.max_eligibility_nonzeros());
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> theta = random_theta(n, 100 + static_cast<std::uint64_t>(trial), 1.0);
      const auto obs = random_obs(rng);
      double action[2];
      const double sampled = policy.sample(theta.data(), obs.data(), rng, action);
      const double log_p = policy.log_prob_and_eligibility(theta.data(), obs.data(), action, g);
      CHECK(log_p == Approx(sampled).epsilon(1e-12));
      CHECK(log_p == Approx(policy.log_prob(theta.data(), obs.data(), action)).epsilon(1e-12));
      REQUIRE(g.count <= policy.max_eligibility_nonzeros());
      const std::vector<double> e = dense(g, n);
      for (std::size_t k = 0; k < n; ++k) {
        const double h = 1e-6;
        const double saved = theta[k];
        theta[k] = saved + h;
        const double up = policy.log_prob(theta.data(), obs.data(), action);
        theta[k] = saved - h;
        const double down = policy.log_prob(theta.data(), obs.data(), action);
        theta[k] = saved;
        const double fd = (up - down) / (2 * h);
        INFO(chorus::to_string(kind) << " trial " << trial << " param " << k);
        CHECK(e[k] == Approx(fd).margin(1e-6).epsilon(1e-5));
      }
    }
  }
}

TEST_CASE("grid eligibility touches only the active box and the sigma parameters", "[gaussian]") {
  const GaussianPolicy policy(FeatureKind::kGrid);
  const std::vector<double> theta = random_theta(policy.num_params(), 5, 0.5);
  SparseGradient g;
  g.reserve(policy.max_eligibility_nonzeros());
  const double obs[3] = {0.6, 0.2, 1.0};  // box (4 * 8 + 1) * 2 + 1 = 67
  const double action[2] = {0.4, 0.8};
  policy.log_prob_and_eligibility(theta.data(), obs, action, g);
  REQUIRE(g.count == 4);
  CHECK(g.index[0] == policy.mean_param(0, 67));
  CHECK(g.index[1] == policy.mean_param(1, 67));
  CHECK(g.index[2] == policy.sigma_param(0));
  CHECK(g.index[3] == policy.sigma_param(1));
}

TEST_CASE("samples follow N(mu, sigma^2) and are reproducible from the seed", "[gaussian]") {
  const GaussianPolicy policy(FeatureKind::kBroad);
  std::vector<double> theta(policy.num_params(), 0.0);
  theta[policy.mean_param(0, 0)] = 2.0;     // μ0 = sigmoid(2 φ1)
  theta[policy.sigma_param(0)] = -2.0;      // σ0 = sigmoid(−2)
  theta[policy.mean_param(1, 4)] = -1.0;    // μ1 = sigmoid(−(1 − φ2))
  const double obs[3] = {0.5, 0.25, 0.0};
  double mean[2], sigma[2];
  policy.mean_and_sigma(theta.data(), obs, mean, sigma);
  CHECK(mean[0] == Approx(1.0 / (1.0 + std::exp(-1.0))));
  CHECK(mean[1] == Approx(1.0 / (1.0 + std::exp(0.75))));
  CHECK(sigma[0] == Approx(1.0 / (1.0 + std::exp(2.0))));
  Rng rng(3);
  const int n = 20000;
  double sum[2] = {0, 0}, sum_sq[2] = {0, 0};
  for (int i = 0; i < n; ++i) {
    double a[2];
    policy.sample(theta.data(), obs, rng, a);
    for (int d = 0; d < 2; ++d) {
      sum[d] += a[d];
      sum_sq[d] += (a[d] - mean[d]) * (a[d] - mean[d]);
    }
  }
  for (int d = 0; d < 2; ++d) {
    CHECK(std::abs(sum[d] / n - mean[d]) < 4 * sigma[d] / std::sqrt(n));
    CHECK(std::sqrt(sum_sq[d] / n) == Approx(sigma[d]).epsilon(0.03));
  }
  Rng a(9), b(9);
  for (int i = 0; i < 50; ++i) {
    double x[2], y[2];
    CHECK(policy.sample(theta.data(), obs, a, x) == policy.sample(theta.data(), obs, b, y));
    CHECK(x[0] == y[0]);
    CHECK(x[1] == y[1]);
  }
}

TEST_CASE("extreme parameters give finite log densities and eligibilities", "[gaussian]") {
  for (const FeatureKind kind : {FeatureKind::kBroad, FeatureKind::kGrid}) {
    const GaussianPolicy policy(kind);
    SparseGradient g;
    g.reserve(policy.max_eligibility_nonzeros());
    for (const double mean_param : {-1e6, 0.0, 1e6}) {
      for (const double sigma_param : {-1e6, -30.0, 0.0, 1e6}) {
        std::vector<double> theta(policy.num_params(), mean_param);
        theta[policy.sigma_param(0)] = sigma_param;
        theta[policy.sigma_param(1)] = sigma_param;
        const double obs[3] = {0.9, 0.1, 1.0};
        const double action[2] = {1.3, -0.2};
        const double log_p = policy.log_prob_and_eligibility(theta.data(), obs, action, g);
        INFO(chorus::to_string(kind) << " mean " << mean_param << " sigma " << sigma_param);
        CHECK(std::isfinite(log_p));
        for (std::size_t i = 0; i < g.count; ++i) CHECK(std::isfinite(g.value[i]));
        Rng rng(1);
        double drawn[2];
        CHECK(std::isfinite(policy.sample(theta.data(), obs, rng, drawn)));
        CHECK(std::isfinite(drawn[0]));
      }
    }
  }
}

TEST_CASE("a learner with the Gaussian policy never applies a non-finite update", "[gaussian][learner]") {
  const GaussianPolicy policy(FeatureKind::kGrid);
  chorus::LearnerOptions options;
  options.alpha = 0.02;
  chorus::Learner learner(policy, 0, 2, options);
  // A target with a very narrow σ at the behavior's action: ln π ≈ +40, and a behavior
  // density of 1e-300 makes ρ overflow.
  std::vector<double> theta(policy.num_params(), 0.0);
  theta[policy.sigma_param(0)] = -19.0;
  theta[policy.sigma_param(1)] = -19.0;
  learner.set_theta(theta);
  const double obs[3] = {0.5, 0.5, 0.0};
  const double action[2] = {0.5, 0.5};
  const double rewards[2] = {0.01, -0.01};
  learner.step(obs, action, 1e-300, rewards, chorus::kInitialPolicy);
  CHECK(learner.counters().nonfinite_updates >= 1);
  for (double t : learner.theta()) REQUIRE(std::isfinite(t));
  // Ordinary steps afterwards still learn, and stay finite.
  Rng rng(4);
  for (int i = 0; i < 200; ++i) {
    const auto o = random_obs(rng);
    double a[2];
    const double log_b = policy.sample(learner.theta().data(), o.data(), rng, a);
    learner.step(o.data(), a, std::exp(log_b), rewards, 0);
  }
  CHECK(learner.counters().steps_trained >= 200);
  for (double t : learner.theta()) REQUIRE(std::isfinite(t));
}
