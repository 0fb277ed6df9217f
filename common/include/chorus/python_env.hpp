#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "chorus/linear_gaussian_policy.hpp"
#include "chorus/policy.hpp"
#include "chorus/registry.hpp"

namespace chorus {

/// The shapes a Python environment's description announces (the EnvSpec's config_text of
/// chorus.serve_actor, JSON: {"name": ..., "observation": {"discrete": N} or {"box": [D]},
/// "action": {"discrete": A} or {"box": [M], "low": [M numbers], "high": [M numbers]},
/// "tasks": [...]}). Only what the learners have a policy for is accepted: a Discrete
/// observation (a state index) or a Box observation of shape (D,) (a feature vector), with
/// Discrete actions (TabularSoftmaxPolicy, LinearSoftmaxPolicy) or Box actions of shape (M,),
/// M <= 16, with finite bounds low < high (LinearGaussianPolicy); anything else throws
/// InputError naming the space and what is supported.
EnvShape python_env_shape(const std::string& config_text);

/// The bounds of a Python environment's Box action space (empty for Discrete actions); throws
/// InputError as python_env_shape does.
ActionBox python_action_box(const std::string& config_text);

/// The learners' metric for an environment they cannot simulate: a weighted importance
/// sampling estimate of a task's average reward under its current policy π_θ, from the last
/// `window` steps of the stream, Σ ρ_i r_i / Σ ρ_i with ρ_i = π_θ(a_i|s_i) / b(a_i|s_i): a ratio of
/// probabilities for discrete actions, of densities (of the unclipped sample) for continuous ones,
/// computed as exp(ln π_θ − ln b − max) so that neither overflows.
/// It corrects the action choices, not the state distribution (the states are the
/// behavior's): an estimate, named "wis_avg_reward".
class WisEstimator final : public Evaluator {
 public:
  /// Estimates for `policy` (outliving the estimator) over the last `window` (> 0) steps.
  WisEstimator(const Policy& policy, const EnvShape& shape, std::size_t window);
  const std::string& metric() const override { return metric_; }
  void observe(const double* obs, const double* action, double behavior_prob, const double* rewards) override;
  bool observes_stream() const override { return true; }
  /// NaN before the first step, or when π_θ gives every step of the window probability 0.
  double evaluate(std::size_t task, const double* theta) override;
  /// Steps in the window now.
  std::size_t size() const { return count_; }

 private:
  const Policy& policy_;
  std::size_t obs_dim_, action_dim_, tasks_, window_;
  std::vector<double> obs_, actions_, log_behavior_, rewards_;  // ring buffers of `window` steps
  std::size_t next_ = 0, count_ = 0;
  std::string metric_ = "wis_avg_reward";
};

}  // namespace chorus
