#include "chorus/linear_policy.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace chorus {

LinearSoftmaxPolicy::LinearSoftmaxPolicy(std::size_t observation_dim, std::size_t num_actions)
    : observation_dim_(observation_dim), num_actions_(num_actions), features_(observation_dim + 1) {
  if (observation_dim == 0 || num_actions == 0)
    throw std::invalid_argument("linear softmax policy needs an observation and actions");
  if (num_actions > kMaxActions)
    throw std::invalid_argument("linear softmax policy supports at most " + std::to_string(kMaxActions) +
                                " actions, not " + std::to_string(num_actions));
}

double LinearSoftmaxPolicy::shifted_logits(const double* theta, const double* obs, double* logits) const {
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < num_actions_; ++a) {
    const double z = box_activation(theta + a * features_, obs, observation_dim_);
    logits[a] = z;
    top = std::max(top, z);
  }
  double total = 0.0;
  for (std::size_t a = 0; a < num_actions_; ++a) {
    logits[a] -= top;
    total += std::exp(logits[a]);
  }
  return std::log(total);
}

void LinearSoftmaxPolicy::probabilities(const double* theta, const double* obs, double* probs) const {
  const double log_total = shifted_logits(theta, obs, probs);
  for (std::size_t a = 0; a < num_actions_; ++a) probs[a] = std::exp(probs[a] - log_total);
}

double LinearSoftmaxPolicy::sample(const double* theta, const double* obs, Rng& rng, double* action) const {
  double logits[kMaxActions];
  const double log_total = shifted_logits(theta, obs, logits);
  double probs[kMaxActions];
  for (std::size_t a = 0; a < num_actions_; ++a) probs[a] = std::exp(logits[a] - log_total);
  const std::size_t chosen = draw_categorical(probs, num_actions_, rng.uniform());
  action[0] = static_cast<double>(chosen);
  return logits[chosen] - log_total;
}

double LinearSoftmaxPolicy::log_prob(const double* theta, const double* obs, const double* action) const {
  double logits[kMaxActions];
  const double log_total = shifted_logits(theta, obs, logits);
  return logits[static_cast<std::size_t>(action[0])] - log_total;
}

double LinearSoftmaxPolicy::log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                                     SparseGradient& eligibility) const {
  double logits[kMaxActions];
  const double log_total = shifted_logits(theta, obs, logits);
  const auto chosen = static_cast<std::size_t>(action[0]);
  eligibility.count = 0;
  for (std::size_t b = 0; b < num_actions_; ++b) {
    const double weight = (b == chosen ? 1.0 : 0.0) - std::exp(logits[b] - log_total);
    for (std::size_t k = 0; k < features_; ++k)
      eligibility.push(static_cast<std::uint32_t>(b * features_ + k), k < observation_dim_ ? weight * obs[k] : weight);
  }
  return logits[chosen] - log_total;
}

void LinearSoftmaxPolicy::value_features(const double* obs, SparseGradient& features) const {
  box_features(obs, observation_dim_, features);
}

}  // namespace chorus
