#pragma once
#include <cstddef>
#include <vector>

#include "chorus/policy.hpp"

namespace chorus {

/// Step sizes and trace decay of a DifferentialCritic.
struct CriticOptions {
  double step = 0.3;        ///< β: value step size, in (0, 1]
  double rate_ratio = 0.1;  ///< η: the average-reward estimate moves at η·β, η in (0, 1]
  double lambda = 0.0;      ///< λ: trace decay of the value trace, in [0, 1]
};

/// Everything a DifferentialCritic needs to resume exactly (see LearnerState).
struct CriticState {
  std::vector<double> weights;  ///< w: v(s) = w · x(s)
  std::vector<double> trace;    ///< z (all zeros while λ = 0)
  double reward_rate = 0.0;     ///< r̄
};

/// One step of an importance-weighted trace and the vector it drives, in one dense pass plus
/// g's non-zeros: z ← decay · z + weight · g, then target += scale · z (z and target of equal
/// length). The critic's value trace and the actor's trace z_θ both step this way.
void trace_step(std::vector<double>& z, double* target, double decay, double weight, const SparseGradient& g,
                double scale);

/// A linear differential (average-reward) TD(λ) critic learned off-policy with per-decision
/// importance weights, for one task. With features x(s) (a one-hot state for the tabular
/// maze, the policy's own features for the crawler), per step s → s′ with reward r and
/// (truncated) importance weight ρ̄:
///   δ = r − r̄ + v(s′) − v(s),   z ← ρ̄ (λ z + x(s)),   w ← w + β δ z,   r̄ ← r̄ + η β ρ̄ δ.
/// With λ = 0 the trace is never stored: z = ρ̄ x(s) touches only x(s)'s non-zeros.
class DifferentialCritic {
 public:
  /// A critic over `num_features` features, w = 0, r̄ = 0. Throws InputError on bad options.
  DifferentialCritic(std::size_t num_features, CriticOptions options);

  /// v(s) = w · x for the sparse feature vector `x`.
  double value(const SparseGradient& x) const;
  /// δ = r − r̄ + v(x_next) − v(x).
  double td_error(const SparseGradient& x, double reward, const SparseGradient& x_next) const;
  /// Applies one update for the step at features `x` with weight `rho` and TD error `delta`.
  void update(const SparseGradient& x, double rho, double delta);
  /// Sets the trace z to zero (w and r̄ are kept).
  void reset_trace();
  /// Exchanges the trace z with `other` (same length: all of z, or empty while λ = 0).
  void swap_trace(std::vector<double>& other);

  /// The average-reward estimate r̄.
  double reward_rate() const { return state_.reward_rate; }
  /// Options in force.
  const CriticOptions& options() const { return options_; }
  /// A copy of the complete state.
  const CriticState& state() const { return state_; }
  /// Resumes from `state`; throws InputError when its sizes do not fit.
  void restore(const CriticState& state);

  /// Throws InputError naming the first option out of range (flag names as in the CLI).
  static void validate(const CriticOptions& options);

 private:
  CriticOptions options_;
  CriticState state_;
};

/// A linear differential action-value critic for one task, learned off-policy by expected
/// SARSA with Retrace(λ) traces: Q(s, a) = Σ_k Σ_n x_k(s) W_kn ψ_n(a) (x: the policy's value
/// features, ψ: its action features). Per step s, a → s′ with reward r of the task, the target
/// policy π and the step's importance weight ρ̄:
///   δ = r − r̄ + E_{a′∼π(·|s′)}[Q(s′, a′)] − Q(s, a),
///   z ← λ min(ρ̄, 1) z + x(s) ψ(a)ᵀ,   W ← W + β δ z,   r̄ ← r̄ + η β δ.
/// The one-step part needs no importance weight: the action a is given, and the successor's
/// action is averaged under π in closed form, so steps any policy chose teach Q alike; only
/// the trace is cut where π would not have chosen a. With λ = 0 the trace is never stored and
/// z = x(s) ψ(a)ᵀ. W and z are stored row-major (k, n) in CriticState.
class ActionValueCritic {
 public:
  /// A critic over `num_features` state features and `num_action_features` action features,
  /// W = 0, z = 0, r̄ = 0. Throws InputError on bad options.
  ActionValueCritic(std::size_t num_features, std::size_t num_action_features, CriticOptions options);

  /// c_n = Σ_k x_k W_kn for the state features `x`, into `coeffs` (num_action_features() values):
  /// Q(s, a) = c · ψ(a).
  void coefficients(const SparseGradient& x, double* coeffs) const;
  /// Applies one update at state features `x` and action features `psi` with TD error `delta`;
  /// `rho` is the step's importance weight (it cuts the trace: decay λ min(ρ, 1)).
  void update(const SparseGradient& x, const double* psi, double rho, double delta);
  /// Sets the trace z to zero (W and r̄ are kept).
  void reset_trace();
  /// Exchanges the trace z with `other` (same length: all of W's, or empty while λ = 0).
  void swap_trace(std::vector<double>& other);
  /// Length of ψ.
  std::size_t num_action_features() const { return num_action_features_; }
  /// The average-reward estimate r̄.
  double reward_rate() const { return state_.reward_rate; }
  /// A copy of the complete state.
  const CriticState& state() const { return state_; }
  /// Resumes from `state`; throws InputError when its sizes do not fit.
  void restore(const CriticState& state);

 private:
  std::size_t num_action_features_;
  CriticOptions options_;
  CriticState state_;
};

}  // namespace chorus
