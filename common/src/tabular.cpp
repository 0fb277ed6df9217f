#include "chorus/tabular.hpp"

#include "chorus/demand.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace chorus {
namespace {

/// State-to-state transition matrix under action probabilities pi.
Eigen::MatrixXd chain_matrix(const TabularMdp& mdp, const std::vector<double>& pi) {
  const auto n = static_cast<Eigen::Index>(mdp.num_states);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t s = 0; s < mdp.num_states; ++s)
    for (std::size_t a = 0; a < mdp.num_actions; ++a) {
      const double p = pi[s * mdp.num_actions + a];
      for (const auto& o : mdp.outcomes[s * mdp.num_actions + a])
        P(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(o.next_state)) += p * o.probability;
    }
  return P;
}

/// Expected one-step reward of channel k per state under pi.
Eigen::VectorXd policy_rewards(const TabularMdp& mdp, const std::vector<double>& pi, std::size_t k) {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(mdp.num_states));
  for (std::size_t s = 0; s < mdp.num_states; ++s)
    for (std::size_t a = 0; a < mdp.num_actions; ++a)
      r(static_cast<Eigen::Index>(s)) +=
          pi[s * mdp.num_actions + a] * mdp.rewards[(s * mdp.num_actions + a) * mdp.num_rewards + k];
  return r;
}

void check_pi(const TabularMdp& mdp, const std::vector<double>& pi) {
  CHORUS_DEMAND(pi.size() == mdp.num_states * mdp.num_actions, "action probability table has wrong size");
}

}  // namespace

void TabularMdp::check() const {
  CHORUS_DEMAND(outcomes.size() == num_states * num_actions && rewards.size() == num_states * num_actions * num_rewards,
                "TabularMdp sizes disagree");
  for (const auto& list : outcomes) {
    double total = 0.0;
    for (const auto& o : list) {
      CHORUS_DEMAND(o.next_state < num_states, "TabularMdp outcome state out of range");
      total += o.probability;
    }
    CHORUS_DEMAND(std::fabs(total - 1.0) <= 1e-9, "TabularMdp outcome probabilities do not sum to 1");
  }
}

std::vector<double> softmax_table(const TabularSoftmaxPolicy& policy, const double* theta) {
  std::vector<double> pi(policy.num_states() * policy.num_actions());
  for (std::size_t s = 0; s < policy.num_states(); ++s) policy.probabilities(theta, s, pi.data() + s * policy.num_actions());
  return pi;
}

std::vector<double> stationary_distribution(const TabularMdp& mdp, const std::vector<double>& pi) {
  check_pi(mdp, pi);
  const auto n = static_cast<Eigen::Index>(mdp.num_states);
  // d (P − I) = 0 with Σ d = 1: transpose, and replace one (redundant) equation by the sum.
  Eigen::MatrixXd A = chain_matrix(mdp, pi).transpose() - Eigen::MatrixXd::Identity(n, n);
  A.row(n - 1).setOnes();
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  b(n - 1) = 1.0;
  const Eigen::VectorXd d = A.fullPivLu().solve(b);
  std::vector<double> out(d.data(), d.data() + n);
  for (double& v : out) v = std::max(v, 0.0);  // clamp rounding below zero
  return out;
}

double average_reward(const TabularMdp& mdp, const std::vector<double>& pi, std::size_t k) {
  const std::vector<double> d = stationary_distribution(mdp, pi);
  const Eigen::VectorXd r = policy_rewards(mdp, pi, k);
  double total = 0.0;
  for (std::size_t s = 0; s < mdp.num_states; ++s) total += d[s] * r(static_cast<Eigen::Index>(s));
  return total;
}

double restart_average_reward(const TabularMdp& mdp, const std::vector<double>& pi, std::size_t k, double restart) {
  check_pi(mdp, pi);
  CHORUS_DEMAND(restart > 0.0 && restart <= 1.0, "restart probability out of (0, 1]");
  const auto n = static_cast<Eigen::Index>(mdp.num_states);
  // d = (1 − δ) d P + δ u:  (I − (1 − δ) Pᵀ) dᵀ = δ u, nonsingular for δ > 0.
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n) - (1.0 - restart) * chain_matrix(mdp, pi).transpose();
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(n, restart / static_cast<double>(n));
  const Eigen::VectorXd d = A.partialPivLu().solve(u);
  return d.dot(policy_rewards(mdp, pi, k)) / d.sum();
}

double optimal_average_reward(const TabularMdp& mdp, std::size_t k) {
  constexpr double kTau = 0.5;  // self-loop weight of the aperiodic transform
  const std::size_t S = mdp.num_states, A = mdp.num_actions;
  std::vector<double> h(S, 0.0), next(S, 0.0);
  double gain = 0.0;
  for (int iteration = 0; iteration < 1000000; ++iteration) {
    for (std::size_t s = 0; s < S; ++s) {
      double best = -std::numeric_limits<double>::infinity();
      for (std::size_t a = 0; a < A; ++a) {
        double q = mdp.rewards[(s * A + a) * mdp.num_rewards + k];
        for (const auto& o : mdp.outcomes[s * A + a]) q += o.probability * h[o.next_state];
        best = std::max(best, (1.0 - kTau) * q + kTau * h[s]);
      }
      next[s] = best;
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t s = 0; s < S; ++s) {
      lo = std::min(lo, next[s] - h[s]);
      hi = std::max(hi, next[s] - h[s]);
    }
    gain = 0.5 * (lo + hi);
    const double ref = next[0];
    for (std::size_t s = 0; s < S; ++s) h[s] = next[s] - ref;
    if (hi - lo < 1e-12 * std::max(1.0, std::fabs(gain))) break;
  }
  return gain / (1.0 - kTau);
}

std::vector<double> discounted_values(const TabularMdp& mdp, const std::vector<double>& pi, std::size_t k,
                                      double gamma) {
  check_pi(mdp, pi);
  const auto n = static_cast<Eigen::Index>(mdp.num_states);
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n) - gamma * chain_matrix(mdp, pi);
  const Eigen::VectorXd v = A.partialPivLu().solve(policy_rewards(mdp, pi, k));
  return std::vector<double>(v.data(), v.data() + n);
}

std::vector<std::vector<double>> value_gradients(const TabularMdp& mdp, const TabularSoftmaxPolicy& policy,
                                                 const double* theta, std::size_t k, double gamma) {
  const std::vector<double> pi = softmax_table(policy, theta);
  const std::vector<double> v = discounted_values(mdp, pi, k, gamma);
  const std::size_t S = mdp.num_states, A = mdp.num_actions;
  const auto n = static_cast<Eigen::Index>(S);
  // Discounted occupancy M = (I − γP)^{-1}: M(s0, s) = Σ_t γ^t Pr(s_t = s | s_0 = s0).
  const Eigen::MatrixXd M =
      (Eigen::MatrixXd::Identity(n, n) - gamma * chain_matrix(mdp, pi)).partialPivLu().inverse();
  // Advantage-weighted softmax derivative per (s, b): π(b|s) (Q(s,b) − V(s)).
  std::vector<double> local(S * A, 0.0);
  for (std::size_t s = 0; s < S; ++s)
    for (std::size_t b = 0; b < A; ++b) {
      double q = mdp.rewards[(s * A + b) * mdp.num_rewards + k];
      for (const auto& o : mdp.outcomes[s * A + b]) q += gamma * o.probability * v[o.next_state];
      local[s * A + b] = pi[s * A + b] * (q - v[s]);
    }
  std::vector<std::vector<double>> grad(S, std::vector<double>(S * A, 0.0));
  for (std::size_t s0 = 0; s0 < S; ++s0)
    for (std::size_t s = 0; s < S; ++s)
      for (std::size_t b = 0; b < A; ++b)
        grad[s0][s * A + b] = M(static_cast<Eigen::Index>(s0), static_cast<Eigen::Index>(s)) * local[s * A + b];
  return grad;
}

}  // namespace chorus
