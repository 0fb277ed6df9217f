#include "chorus/transition.hpp"

#include <cmath>

namespace chorus {
namespace {
bool all_finite(const std::vector<double>& values) {
  for (double v : values)
    if (!std::isfinite(v)) return false;
  return true;
}
bool is_index_below(double value, std::size_t limit) {
  return value >= 0.0 && value < static_cast<double>(limit) && value == std::floor(value);
}
}  // namespace

void append_steps(TransitionBatch& target, const TransitionBatch& source, std::size_t begin, std::size_t end) {
  auto append = [&](auto& to, const auto& from, std::size_t width) {
    to.insert(to.end(), from.begin() + static_cast<std::ptrdiff_t>(begin * width),
              from.begin() + static_cast<std::ptrdiff_t>(end * width));
  };
  append(target.observations, source.observations, source.observation_dim);
  append(target.actions, source.actions, source.action_dim);
  append(target.behavior_prob, source.behavior_prob, 1);
  append(target.behavior_policy, source.behavior_policy, 1);
  append(target.param_version, source.param_version, 1);
  append(target.rewards, source.rewards, source.num_rewards);
  append(target.signals, source.signals, source.num_signals);
}

BatchProblem validate_batch(const TransitionBatch& batch, const EnvShape& shape) {
  if (batch.observation_dim != shape.observation_dim || batch.action_dim != shape.action_dim ||
      batch.num_rewards != shape.reward_names.size())
    return BatchProblem::kWrongShape;
  const std::size_t n = batch.size();
  if (batch.observations.size() != n * batch.observation_dim || batch.actions.size() != n * batch.action_dim ||
      batch.behavior_policy.size() != n || batch.param_version.size() != n ||
      batch.rewards.size() != n * batch.num_rewards)
    return BatchProblem::kInconsistentSizes;
  if ((batch.num_signals != 0 && batch.num_signals != shape.signal_names.size()) ||
      batch.signals.size() != n * batch.num_signals || !all_finite(batch.signals))
    return BatchProblem::kBadSignals;
  if (!all_finite(batch.observations) || !all_finite(batch.actions) || !all_finite(batch.rewards))
    return BatchProblem::kNonFinite;
  if (shape.num_states > 0) {
    for (double s : batch.observations)
      if (!is_index_below(s, shape.num_states)) return BatchProblem::kBadObservation;
  }
  if (shape.discrete_actions()) {
    for (double a : batch.actions)
      if (!is_index_below(a, shape.num_actions)) return BatchProblem::kBadAction;
  }
  for (double p : batch.behavior_prob) {
    if (!std::isfinite(p) || p <= 0.0 || (shape.discrete_actions() && p > 1.0)) return BatchProblem::kBadBehaviorProb;
  }
  for (std::int32_t id : batch.behavior_policy) {
    if (id < kInitialPolicy || id >= static_cast<std::int64_t>(kMaxPolicyId)) return BatchProblem::kBadPolicyId;
  }
  return BatchProblem::kOk;
}

const char* to_string(BatchProblem problem) {
  switch (problem) {
    case BatchProblem::kOk: return "ok";
    case BatchProblem::kWrongShape: return "dimensions differ from the environment's";
    case BatchProblem::kInconsistentSizes: return "inconsistent array lengths";
    case BatchProblem::kNonFinite: return "non-finite value";
    case BatchProblem::kBadObservation: return "state index out of range";
    case BatchProblem::kBadAction: return "action index out of range";
    case BatchProblem::kBadBehaviorProb: return "behavior probability out of range";
    case BatchProblem::kBadPolicyId: return "behavior policy id out of range";
    case BatchProblem::kBadSignals: return "raw signals of another width than the environment's, or not finite";
  }
  return "unknown";
}

}  // namespace chorus
