#pragma once
#include <cstddef>
#include <vector>

#include "chorus/policy.hpp"

namespace chorus {

/// A finite MDP with a vector reward, in the form needed for exact evaluation.
struct TabularMdp {
  /// One possible outcome of (s, a).
  struct Outcome {
    std::size_t next_state;
    double probability;
  };
  std::size_t num_states = 0;
  std::size_t num_actions = 0;
  std::size_t num_rewards = 0;
  std::vector<std::vector<Outcome>> outcomes;  ///< [s * num_actions + a]
  std::vector<double> rewards;                 ///< [(s * num_actions + a) * num_rewards + k], expected r

  /// Throws InvariantError (CHORUS_DEMAND) when sizes disagree or an outcome list does not sum to 1.
  void check() const;
};

/// Action probabilities of a tabular softmax θ: [s * A + a].
std::vector<double> softmax_table(const TabularSoftmaxPolicy& policy, const double* theta);

/// Stationary state distribution of the chain the MDP follows under action probabilities
/// `pi` ([s * A + a]); requires an irreducible chain (any softmax with finite θ on a
/// connected maze). Solved directly (Eigen), not by iteration.
std::vector<double> stationary_distribution(const TabularMdp& mdp, const std::vector<double>& pi);

/// Long-run average reward per step of channel `k` under `pi`.
double average_reward(const TabularMdp& mdp, const std::vector<double>& pi, std::size_t k);

/// Long-run average reward per step of channel `k` under `pi` from a uniform start, on the
/// chain that restarts in a uniform state with probability `restart` per step: well defined and
/// well conditioned also when `pi` is so nearly deterministic that the chain is (numerically)
/// reducible, where average_reward()'s stationary distribution is not unique. It differs from
/// average_reward() of an irreducible chain by about `restart` times its mixing time.
double restart_average_reward(const TabularMdp& mdp, const std::vector<double>& pi, std::size_t k, double restart);

/// Largest long-run average reward per step of channel `k` over all policies (relative value
/// iteration on the aperiodic transform τI + (1−τ)P, to 1e-12 in span).
double optimal_average_reward(const TabularMdp& mdp, std::size_t k);

/// Discounted values V^π(s) of channel `k`, for all s.
std::vector<double> discounted_values(const TabularMdp& mdp, const std::vector<double>& pi, std::size_t k,
                                      double gamma);

/// Exact ∂V^π(s)/∂θ of channel k for a tabular softmax policy, for every start state s:
/// row s of the returned [S][S*A] matrix (policy gradient theorem with the discounted
/// occupancy from s). Used to check the learner's expected update.
std::vector<std::vector<double>> value_gradients(const TabularMdp& mdp, const TabularSoftmaxPolicy& policy,
                                                 const double* theta, std::size_t k, double gamma);

}  // namespace chorus
