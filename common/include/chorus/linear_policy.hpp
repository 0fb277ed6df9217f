#pragma once
#include <cstddef>

#include "chorus/policy.hpp"

namespace chorus {

/// θ_row · x over x = (obs_0, ..., obs_{D-1}, 1): a linear policy's activation of one row of
/// D + 1 weights (the last the constant feature's).
inline double box_activation(const double* row, const double* obs, std::size_t dim) {
  double z = row[dim];  // the constant feature x_D = 1
  for (std::size_t k = 0; k < dim; ++k) z += row[k] * obs[k];
  return z;
}

/// Writes x = (obs_0, ..., obs_{D-1}, 1) into `features` (overwritten; D + 1 entries, the
/// zeros included): the features of a Box observation of `dim` values.
inline void box_features(const double* obs, std::size_t dim, SparseGradient& features) {
  features.count = 0;
  for (std::size_t k = 0; k < dim; ++k) features.push(static_cast<std::uint32_t>(k), obs[k]);
  features.push(static_cast<std::uint32_t>(dim), 1.0);
}

/// Linear softmax policy over a feature vector observation (Python Box observations with
/// Discrete actions): features x = (obs_0, ..., obs_{D-1}, 1) (the observation and a bias),
///   π(a | x) = exp(θ_a · x) / Σ_b exp(θ_b · x),
/// θ laid out row-major per action, θ[a * (D + 1) + k]. Eligibility
/// ∂ ln π(a | x) / ∂θ_bk = x_k ([b = a] − π(b | x)): every parameter of every action (the
/// zero features included: a dense vector of num_params() entries). The critic features are x.
class LinearSoftmaxPolicy final : public Policy {
 public:
  /// Largest number of actions (the softmax is computed on the stack).
  static constexpr std::size_t kMaxActions = 64;

  /// A policy over observations of `observation_dim` (>= 1) values and `num_actions`
  /// (1..kMaxActions) actions; throws std::invalid_argument otherwise.
  LinearSoftmaxPolicy(std::size_t observation_dim, std::size_t num_actions);
  std::size_t num_params() const override { return num_actions_ * features_; }
  std::size_t max_eligibility_nonzeros() const override { return num_params(); }
  double sample(const double* theta, const double* obs, Rng& rng, double* action) const override;
  double log_prob(const double* theta, const double* obs, const double* action) const override;
  double log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                  SparseGradient& eligibility) const override;
  std::size_t num_value_features() const override { return features_; }
  std::size_t max_value_features() const override { return features_; }
  void value_features(const double* obs, SparseGradient& features) const override;

  /// Writes π(· | obs) (num_actions doubles) into `probs`.
  void probabilities(const double* theta, const double* obs, double* probs) const;
  /// Length of x: observation_dim + 1.
  std::size_t num_features() const { return features_; }
  /// Number of actions.
  std::size_t num_actions() const { return num_actions_; }

 private:
  /// Writes θ_a · x − max_b θ_b · x of every action into `shifted_logits` and returns
  /// ln Σ_b exp(θ_b · x − max) (overflow-free log partition, relative to the max).
  double shifted_logits(const double* theta, const double* obs, double* shifted_logits) const;

  std::size_t observation_dim_, num_actions_, features_;
};

}  // namespace chorus
