#include "chorus/policy.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace chorus {

std::size_t draw_categorical(const double* probs, std::size_t n, double u) {
  std::size_t chosen = n - 1;
  while (chosen > 0 && probs[chosen] == 0.0) --chosen;
  double cumulative = 0.0;
  for (std::size_t a = 0; a < n; ++a) {
    cumulative += probs[a];
    if (u < cumulative) return a;
  }
  return chosen;
}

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
  if (num_actions > kMaxActions)
    throw std::invalid_argument("softmax policy supports at most " + std::to_string(kMaxActions) + " actions, not " +
                                std::to_string(num_actions));
}

void TabularSoftmaxPolicy::probabilities(const double* theta, std::size_t state, double* probs) const {
  double max_theta = 0.0;
  const double inv = 1.0 / shifted_exponentials(theta + state * num_actions_, probs, max_theta);
  for (std::size_t a = 0; a < num_actions_; ++a) probs[a] *= inv;
}

double TabularSoftmaxPolicy::sample(const double* theta, const double* obs, Rng& rng, double* action) const {
  const double* row = theta + row_begin(obs);
  double probs[kMaxActions];
  double max_theta = 0.0;
  const double total = shifted_exponentials(row, probs, max_theta);
  const double inv = 1.0 / total;
  for (std::size_t a = 0; a < num_actions_; ++a) probs[a] *= inv;
  const std::size_t chosen = draw_categorical(probs, num_actions_, rng.uniform());
  action[0] = static_cast<double>(chosen);
  return row[chosen] - max_theta - std::log(total);  // ln P, stable (the same sum as the draw)
}

double TabularSoftmaxPolicy::log_prob(const double* theta, const double* obs, const double* action) const {
  const auto chosen = static_cast<std::size_t>(action[0]);
  CHORUS_DEMAND(chosen < num_actions_, "action index outside the policy's actions");
  const double* row = theta + row_begin(obs);
  double shifted[kMaxActions];
  double max_theta = 0.0;
  const double total = shifted_exponentials(row, shifted, max_theta);
  return row[chosen] - max_theta - std::log(total);
}

double TabularSoftmaxPolicy::log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                                      SparseGradient& eligibility) const {
  const auto chosen = static_cast<std::size_t>(action[0]);
  CHORUS_DEMAND(chosen < num_actions_, "action index outside the policy's actions");
  double shifted_chosen = 0.0, weight_chosen = 0.0;
  const double total = softmax_eligibility(theta, obs, chosen, eligibility, shifted_chosen, weight_chosen);
  return shifted_chosen - std::log(total);
}

void TabularSoftmaxPolicy::action_features(const double* action, double* out) const {
  const auto chosen = static_cast<std::size_t>(action[0]);
  CHORUS_DEMAND(chosen < num_actions_, "action index outside the policy's actions");
  for (std::size_t a = 0; a < num_actions_; ++a) out[a] = a == chosen ? 1.0 : 0.0;
}

void TabularSoftmaxPolicy::expected_action_features(const double* theta, const double* obs, double* out) const {
  probabilities(theta, state_of(obs), out);
}

void TabularSoftmaxPolicy::expected_gradient(const double* theta, const double* obs, const double* coeffs,
                                             SparseGradient& gradient) const {
  double probs[kMaxActions];
  probabilities(theta, state_of(obs), probs);
  double mean = 0.0;
  for (std::size_t a = 0; a < num_actions_; ++a) mean += coeffs[a] * probs[a];
  const std::size_t base = row_begin(obs);
  gradient.count = 0;
  for (std::size_t a = 0; a < num_actions_; ++a)
    gradient.push(static_cast<std::uint32_t>(base + a), probs[a] * (coeffs[a] - mean));
}

}  // namespace chorus
