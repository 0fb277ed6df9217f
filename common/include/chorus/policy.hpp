#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "chorus/random.hpp"

namespace chorus {

/// A sparse gradient with preallocated storage: `count` pairs (index[i], value[i]).
/// Policies write their eligibility ∂ ln π / ∂θ here without allocating.
struct SparseGradient {
  std::vector<std::uint32_t> index;
  std::vector<double> value;
  std::size_t count = 0;

  /// Reserves room for `capacity` non-zeros; call once before the hot loop.
  void reserve(std::size_t capacity) {
    index.resize(capacity);
    value.resize(capacity);
    count = 0;
  }
  /// Appends one non-zero (the caller guarantees capacity).
  void push(std::uint32_t i, double v) {
    index[count] = i;
    value[count] = v;
    ++count;
  }
};

/// A parameterized stochastic policy π(a | s; θ). Parameters live outside the policy (one
/// Policy object serves every task's θ), so a policy is stateless and thread-compatible.
class Policy {
 public:
  virtual ~Policy() = default;
  /// Length of θ.
  virtual std::size_t num_params() const = 0;
  /// Upper bound on the non-zeros of one eligibility vector.
  virtual std::size_t max_eligibility_nonzeros() const = 0;
  /// Draws an action for `obs` into `action` and returns ln π(action | obs) (log probability
  /// for discrete actions, log density of the unclipped sample for continuous ones).
  virtual double sample(const double* theta, const double* obs, Rng& rng, double* action) const = 0;
  /// ln π(action | obs; θ).
  virtual double log_prob(const double* theta, const double* obs, const double* action) const = 0;
  /// ln π(action | obs; θ) and, into `eligibility`, its gradient ∂ ln π / ∂θ (overwritten).
  virtual double log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                          SparseGradient& eligibility) const = 0;
  /// Indices of θ that π(·|obs) depends on, into `indices` (overwritten). The default is all
  /// of θ; policies whose probabilities read few parameters say which.
  virtual void param_support(const double* obs, std::vector<std::uint32_t>& indices) const;
  /// The initial parameters (θ = 0 unless a policy says otherwise).
  virtual std::vector<double> initial_params() const { return std::vector<double>(num_params(), 0.0); }
};

/// Tabular softmax policy (paper §4.1): P(a_i | s) = exp θ_i(s) / Σ_k exp θ_k(s), with
/// θ laid out row-major as θ[s * num_actions + a]. The observation is the state index.
class TabularSoftmaxPolicy final : public Policy {
 public:
  /// A policy over `num_states` states and `num_actions` (>= 1) actions.
  TabularSoftmaxPolicy(std::size_t num_states, std::size_t num_actions);
  std::size_t num_params() const override { return num_states_ * num_actions_; }
  std::size_t max_eligibility_nonzeros() const override { return num_actions_; }
  double sample(const double* theta, const double* obs, Rng& rng, double* action) const override;
  double log_prob(const double* theta, const double* obs, const double* action) const override;
  double log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                  SparseGradient& eligibility) const override;
  void param_support(const double* obs, std::vector<std::uint32_t>& indices) const override;

  /// Writes the action probabilities of `state` (num_actions doubles) into `probs`.
  void probabilities(const double* theta, std::size_t state, double* probs) const;
  /// Number of states.
  std::size_t num_states() const { return num_states_; }
  /// Number of actions.
  std::size_t num_actions() const { return num_actions_; }

 private:
  std::size_t state_of(const double* obs) const;
  std::size_t num_states_;
  std::size_t num_actions_;
};

}  // namespace chorus
