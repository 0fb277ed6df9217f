#pragma once
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "chorus/learner.hpp"
#include "chorus/policy.hpp"
#include "chorus/random.hpp"

namespace chorus::test {

/// θ with independent N(0, scale²) entries.
inline std::vector<double> random_theta(std::size_t n, std::uint64_t seed, double scale) {
  Rng rng(seed);
  std::vector<double> theta(n);
  for (double& t : theta) t = scale * rng.normal();
  return theta;
}

/// The dense references' --sigma-lift-at, written apart from Policy::widen_params: every
/// state-independent parameter θ_σ whose σ = sigmoid(θ_σ) is below `to` becomes logit(to).
inline void lift_spreads(const Policy& policy, std::vector<double>& theta, double to) {
  for (std::size_t i = policy.state_independent_begin(); i < theta.size(); ++i)
    if (1.0 / (1.0 + std::exp(-theta[i])) < to) theta[i] = std::log(to / (1.0 - to));
}

/// `o` whose policy spreads below `to` are raised to it at stream step `at` (--sigma-lift-at).
inline LearnerOptions with_sigma_lift(LearnerOptions o, double at, double to) {
  o.sigma_lift_at = at;
  o.sigma_lift_to = to;
  return o;
}

/// The eligibility as a dense vector (summing repeated indices, if any).
inline std::vector<double> dense(const SparseGradient& g, std::size_t n) {
  std::vector<double> out(n, 0.0);
  for (std::size_t i = 0; i < g.count; ++i) {
    REQUIRE(g.index[i] < n);
    out[g.index[i]] += g.value[i];
  }
  return out;
}

/// Central finite differences (ln π(θ + h e_i) − ln π(θ − h e_i)) / 2h, h = 1e-6, of every
/// parameter: a reference for the analytic eligibility the Learner uses.
inline std::vector<double> numeric_eligibility(const Policy& policy, std::vector<double> theta, const double* obs,
                                               const double* action) {
  std::vector<double> g(theta.size());
  const double h = 1e-6;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    const double keep = theta[i];
    theta[i] = keep + h;
    const double up = policy.log_prob(theta.data(), obs, action);
    theta[i] = keep - h;
    const double down = policy.log_prob(theta.data(), obs, action);
    theta[i] = keep;
    g[i] = (up - down) / (2 * h);
  }
  return g;
}

}  // namespace chorus::test
