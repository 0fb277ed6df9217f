#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "chorus/environment.hpp"

namespace chorus {

/// Behavior policy id of the initial policy (θ = 0): the paper's "random policy".
constexpr std::int32_t kInitialPolicy = -1;
/// Behavior policy ids are task indices below this: the environment's tasks first, then the
/// tasks learners add at runtime (reward expressions; the actor's schedule, at most this many).
constexpr std::int32_t kMaxPolicyId = 256;

/// Consecutive transitions of one actor, struct of arrays (the core twin of the wire type).
/// Step i has sequence number first_seq + i and carries s_i, a_i, π'(a_i|s_i), which policy
/// (task index or kInitialPolicy) and which parameter version chose it, and r_i per task.
struct TransitionBatch {
  std::uint64_t actor_id = 0;
  std::uint32_t epoch = 0;
  std::uint64_t first_seq = 0;
  std::uint32_t observation_dim = 0;
  std::uint32_t action_dim = 0;
  std::uint32_t num_rewards = 0;
  std::uint32_t num_signals = 0;              ///< raw signals per step (EnvShape::signal_names; 0: none)
  std::vector<double> observations;           ///< size() * observation_dim
  std::vector<double> actions;                ///< size() * action_dim
  std::vector<double> behavior_prob;          ///< size(): probability or density, > 0
  std::vector<std::int32_t> behavior_policy;  ///< size()
  std::vector<std::uint32_t> param_version;   ///< size()
  std::vector<double> rewards;                ///< size() * num_rewards
  std::vector<double> signals;                ///< size() * num_signals: what the rewards are made of

  /// Number of steps in the batch.
  std::size_t size() const { return behavior_prob.size(); }
  /// Empties the arrays (keeps their capacity) and sets the first sequence number.
  void clear(std::uint64_t first) {
    first_seq = first;
    observations.clear();
    actions.clear();
    behavior_prob.clear();
    behavior_policy.clear();
    param_version.clear();
    rewards.clear();
    signals.clear();
  }
  /// Reserves room for `steps` steps.
  void reserve(std::size_t steps) {
    observations.reserve(steps * observation_dim);
    actions.reserve(steps * action_dim);
    behavior_prob.reserve(steps);
    behavior_policy.reserve(steps);
    param_version.reserve(steps);
    rewards.reserve(steps * num_rewards);
    signals.reserve(steps * num_signals);
  }
  /// Pointer to the observation of step i.
  const double* observation(std::size_t i) const { return observations.data() + i * observation_dim; }
  /// Pointer to the action of step i.
  const double* action(std::size_t i) const { return actions.data() + i * action_dim; }
  /// Pointer to the rewards of step i.
  const double* reward(std::size_t i) const { return rewards.data() + i * num_rewards; }
};

/// Appends steps [begin, end) of `source` to `target` (same dims; `target`'s sequence numbers
/// simply continue).
void append_steps(TransitionBatch& target, const TransitionBatch& source, std::size_t begin, std::size_t end);

/// Why a batch was refused by TransitionBatch validation (kOk when it is well formed).
enum class BatchProblem {
  kOk,
  kWrongShape,         ///< dims differ from the environment's
  kInconsistentSizes,  ///< array lengths disagree with the step count
  kNonFinite,          ///< NaN or infinite observation, action or reward
  kBadObservation,     ///< state index out of range (tabular observations)
  kBadAction,          ///< discrete action not an index in range
  kBadBehaviorProb,    ///< behavior probability <= 0, > 1 (discrete) or not finite
  kBadPolicyId,        ///< behavior policy id not in [-1, kMaxPolicyId)
  kBadSignals,         ///< signal count differs from the environment's (none at all is accepted)
};

/// Checks a batch against the environment's shape: dims, array lengths, finite values, state
/// and action indices in range, behavior probabilities in (0, 1] for discrete actions (> 0
/// and finite for densities), policy ids in [-1, kMaxPolicyId), and either no signals or
/// shape.signal_names.size() finite ones per step.
BatchProblem validate_batch(const TransitionBatch& batch, const EnvShape& shape);

/// Human-readable name of a BatchProblem.
const char* to_string(BatchProblem problem);

}  // namespace chorus
