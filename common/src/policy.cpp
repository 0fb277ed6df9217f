#include "chorus/policy.hpp"

#include <cassert>
#include <cmath>
#include <stdexcept>

namespace chorus {

void Policy::param_support(const double*, std::vector<std::uint32_t>& indices) const {
  indices.resize(num_params());
  for (std::size_t i = 0; i < indices.size(); ++i) indices[i] = static_cast<std::uint32_t>(i);
}

void TabularSoftmaxPolicy::param_support(const double* obs, std::vector<std::uint32_t>& indices) const {
  const std::size_t base = state_of(obs) * num_actions_;
  indices.resize(num_actions_);
  for (std::size_t a = 0; a < num_actions_; ++a) indices[a] = static_cast<std::uint32_t>(base + a);
}

TabularSoftmaxPolicy::TabularSoftmaxPolicy(std::size_t num_states, std::size_t num_actions)
    : num_states_(num_states), num_actions_(num_actions) {
  if (num_states == 0 || num_actions == 0) throw std::invalid_argument("softmax policy needs states and actions");
}

std::size_t TabularSoftmaxPolicy::state_of(const double* obs) const {
  const auto state = static_cast<std::size_t>(obs[0]);
  assert(state < num_states_);
  return state;
}

void TabularSoftmaxPolicy::probabilities(const double* theta, std::size_t state, double* probs) const {
  const double* row = theta + state * num_actions_;
  double max_theta = row[0];
  for (std::size_t a = 1; a < num_actions_; ++a) max_theta = std::max(max_theta, row[a]);
  double total = 0.0;
  for (std::size_t a = 0; a < num_actions_; ++a) {
    probs[a] = std::exp(row[a] - max_theta);
    total += probs[a];
  }
  const double inv = 1.0 / total;
  for (std::size_t a = 0; a < num_actions_; ++a) probs[a] *= inv;
}

namespace {
// Small fixed buffer for per-state probabilities: no allocation in the hot loop.
constexpr std::size_t kMaxStackActions = 64;

/// ln P(a | row) computed stably as θ_a − max − ln Σ exp(θ_k − max).
double log_softmax(const double* row, std::size_t num_actions, std::size_t action) {
  double max_theta = row[0];
  for (std::size_t a = 1; a < num_actions; ++a) max_theta = std::max(max_theta, row[a]);
  double total = 0.0;
  for (std::size_t a = 0; a < num_actions; ++a) total += std::exp(row[a] - max_theta);
  return row[action] - max_theta - std::log(total);
}
}  // namespace

double TabularSoftmaxPolicy::sample(const double* theta, const double* obs, Rng& rng, double* action) const {
  const std::size_t state = state_of(obs);
  double probs[kMaxStackActions];
  if (num_actions_ > kMaxStackActions) throw std::length_error("too many actions for the softmax sampler");
  probabilities(theta, state, probs);
  const double u = rng.uniform();
  double cumulative = 0.0;
  // If rounding leaves u above the last partial sum, take the last action that has
  // probability (never one whose probability underflowed to 0).
  std::size_t chosen = num_actions_ - 1;
  while (chosen > 0 && probs[chosen] == 0.0) --chosen;
  for (std::size_t a = 0; a < num_actions_; ++a) {
    cumulative += probs[a];
    if (u < cumulative) {
      chosen = a;
      break;
    }
  }
  action[0] = static_cast<double>(chosen);
  return log_softmax(theta + state * num_actions_, num_actions_, chosen);
}

double TabularSoftmaxPolicy::log_prob(const double* theta, const double* obs, const double* action) const {
  const auto a = static_cast<std::size_t>(action[0]);
  assert(a < num_actions_);
  return log_softmax(theta + state_of(obs) * num_actions_, num_actions_, a);
}

double TabularSoftmaxPolicy::log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                                      SparseGradient& eligibility) const {
  const std::size_t state = state_of(obs);
  const auto chosen = static_cast<std::size_t>(action[0]);
  assert(chosen < num_actions_);
  if (num_actions_ > kMaxStackActions) throw std::length_error("too many actions for the softmax policy");
  const double* row = theta + state * num_actions_;
  double max_theta = row[0];
  for (std::size_t a = 1; a < num_actions_; ++a) max_theta = std::max(max_theta, row[a]);
  double shifted[kMaxStackActions];
  double total = 0.0;
  for (std::size_t a = 0; a < num_actions_; ++a) {
    shifted[a] = std::exp(row[a] - max_theta);
    total += shifted[a];
  }
  const double inv_total = 1.0 / total;
  // ∂ ln P(a_i|s) / ∂θ_k(s) = [k == i] − P(a_k|s)
  eligibility.count = 0;
  const auto base = static_cast<std::uint32_t>(state * num_actions_);
  for (std::size_t a = 0; a < num_actions_; ++a)
    eligibility.push(base + static_cast<std::uint32_t>(a), (a == chosen ? 1.0 : 0.0) - shifted[a] * inv_total);
  return row[chosen] - max_theta - std::log(total);
}

}  // namespace chorus
