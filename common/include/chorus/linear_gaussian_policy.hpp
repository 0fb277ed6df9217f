#pragma once
#include <cstddef>
#include <vector>

#include "chorus/bounded_gaussian.hpp"
#include "chorus/policy.hpp"

namespace chorus {

/// A continuous action space: vectors of M values with finite bounds low_i < high_i.
struct ActionBox {
  std::vector<double> low;   ///< M lower bounds
  std::vector<double> high;  ///< M upper bounds

  /// M, the number of action values.
  std::size_t dim() const { return low.size(); }
  /// Writes `action` clipped into the box, min(max(a_i, low_i), high_i), into `clipped`.
  void clip(const double* action, double* clipped) const;
};

/// Linear-Gaussian policy over a general observation with continuous (Box) actions (Python
/// environments with a Box action space). Features x: the observation (a Box (D,)) followed by
/// a constant 1, K = D + 1; or, for a Discrete observation of N states, the one-hot state, K = N.
/// Per action dimension i (M of them, M <= kMaxActionDim), with width w_i = high_i − low_i:
///   a_i ~ N(μ_i, σ_i²),  μ_i = low_i + w_i · sigmoid(θ_i · x),  σ_i = w_i · sigmoid(θ_σi),
/// each a BoundedGaussian (chorus/bounded_gaussian.hpp: the crawler's σ floor). The mean stays
/// inside the box; σ is state-independent. θ layout (num_params = M K + M): θ[i * K + k] = θ_ik,
/// then θ[M K + i] = θ_σi. At θ = 0 every dimension is N((low_i + high_i) / 2, (w_i / 2)²).
/// The sample is unclipped and every density is that of the unclipped sample, in log space
/// (the environment receives the action clipped into the box: ActionBox::clip).
/// Eligibility non-zeros: the mean weights of the non-zero features of every dimension (M K
/// for a Box observation, zeros included; M for a one-hot), then the M σ parameters. The
/// critic features are x.
class LinearGaussianPolicy final : public Policy {
 public:
  /// Largest number of action dimensions (the moments are computed on the stack).
  static constexpr std::size_t kMaxActionDim = 16;

  /// A policy over Box observations of `observation_dim` values (num_states = 0) or over
  /// `num_states` discrete states (observation_dim must then be 1), with actions in `box`.
  /// Throws std::invalid_argument naming the value for an empty observation, M outside
  /// [1, kMaxActionDim], low and high of different lengths, or bounds not finite with low < high.
  LinearGaussianPolicy(std::size_t observation_dim, std::size_t num_states, ActionBox box);
  std::size_t num_params() const override { return (features_ + 1) * box_.dim(); }
  std::size_t max_eligibility_nonzeros() const override { return (active_features() + 1) * box_.dim(); }
  double sample(const double* theta, const double* obs, Rng& rng, double* action) const override;
  double log_prob(const double* theta, const double* obs, const double* action) const override;
  double log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                  SparseGradient& eligibility) const override;
  void param_support(const double* obs, std::vector<std::uint32_t>& indices) const override;
  std::size_t num_value_features() const override { return features_; }
  std::size_t max_value_features() const override { return active_features(); }
  void value_features(const double* obs, SparseGradient& features) const override;
  /// The M σ parameters, θ[M K ..]: every step touches them.
  std::size_t state_independent_begin() const override { return sigma_param(0); }
  /// σ_i → max(factor · σ_i, floor), within the sigmoid's cap, on every dimension (widened_sigma_param).
  void widen_params(double* theta, const BehaviorSpread& spread) const override {
    for (std::size_t i = 0; i < box_.dim(); ++i)
      theta[sigma_param(i)] = widened_sigma_param(theta[sigma_param(i)], spread.factor, spread.floor);
  }

  /// Writes μ and σ of `obs` under `theta` (M doubles each).
  void mean_and_sigma(const double* theta, const double* obs, double* mean, double* sigma) const;
  /// K, the length of x.
  std::size_t num_features() const { return features_; }
  /// The action box.
  const ActionBox& box() const { return box_; }
  /// Index of θ_ik in θ.
  std::size_t mean_param(std::size_t action_dim, std::size_t feature) const { return action_dim * features_ + feature; }
  /// Index of θ_σi in θ.
  std::size_t sigma_param(std::size_t action_dim) const { return box_.dim() * features_ + action_dim; }

 private:
  using Moments = BoundedGaussian[kMaxActionDim];
  /// Non-zeros of x at most: K (Box observation) or 1 (one-hot).
  std::size_t active_features() const { return num_states_ > 0 ? 1 : features_; }
  /// The one-hot feature of a Discrete observation (checked against num_states).
  std::size_t state_of(const double* obs) const;
  /// θ_i · x for dimension i.
  double activation(const double* theta, const double* obs, std::size_t i) const;
  void moments(const double* theta, const double* obs, Moments& out) const;
  double log_density(const Moments& m, const double* action) const;

  std::size_t observation_dim_, num_states_, features_;
  ActionBox box_;
};

}  // namespace chorus
