#include "chorus/actor.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "chorus/demand.hpp"

namespace chorus {

BehaviorActor::BehaviorActor(std::unique_ptr<Environment> env, const Policy& policy, BehaviorSchedule schedule,
                             std::uint64_t seed, std::uint64_t actor_id, std::uint32_t epoch)
    : env_(std::move(env)),
      policy_(policy),
      cursor_(std::move(schedule), env_->shape().reward_names, seed),
      rng_(seed),
      actor_id_(actor_id),
      epoch_(epoch),
      initial_theta_(policy.initial_params()) {
  const std::size_t tasks = env_->shape().reward_names.size();
  theta_.assign(tasks, nullptr);
  version_.assign(tasks, 0);
  known_.assign(tasks, false);
  action_.assign(env_->shape().action_dim, 0.0);
  rewards_.assign(tasks, 0.0);
}

void BehaviorActor::set_params(std::size_t task, const double* theta, std::uint32_t version) {
  CHORUS_DEMAND(task < theta_.size(), "set_params of task " + std::to_string(task));
  theta_[task] = theta;
  version_[task] = version;
  known_[task] = true;
}

std::size_t BehaviorActor::add_task() {
  theta_.push_back(nullptr);
  version_.push_back(0);
  known_.push_back(false);
  return theta_.size() - 1;
}

void BehaviorActor::forget_params(std::size_t task) {
  CHORUS_DEMAND(task < theta_.size(), "forget_params of task " + std::to_string(task));
  theta_[task] = nullptr;
  known_[task] = false;
}

void BehaviorSpreadOptions::validate() const {
  if (explore_share < 1.0 && widen == 1.0 && sigma_floor == 0.0) {
    std::ostringstream text;  // the share mixes the widened behavior in: without one it would do nothing
    text << "--behavior-explore-share " << explore_share
         << " needs a widened behavior to mix in: give --behavior-widen above 1 or --behavior-sigma-floor above 0";
    throw InputError(text.str());
  }
}

void BehaviorActor::widen_behavior(const BehaviorSpread& spread, std::uint64_t from_step) {
  if (!(spread.factor >= 1.0) || !std::isfinite(spread.factor))
    throw InputError("behavior widening factor " + std::to_string(spread.factor) + " (expected a finite value >= 1)");
  if (!(spread.floor >= 0.0 && spread.floor <= 0.5))
    throw InputError("behavior sigma floor " + std::to_string(spread.floor) + " (expected a value in [0, 0.5])");
  if (!(spread.share > 0.0 && spread.share <= 1.0))
    throw InputError("behavior explore share " + std::to_string(spread.share) + " (expected a value in (0, 1])");
  if (from_step <= next_seq_) {
    widen_ = spread;
    widen_from_ = ~std::uint64_t{0};
  } else {
    pending_widen_ = spread;
    widen_from_ = from_step;
  }
}

double BehaviorActor::sample_behavior(const double* theta, const double* obs) {
  if (widen_.identity()) return policy_.sample(theta, obs, rng_, action_.data());
  widened_theta_.assign(theta, theta + initial_theta_.size());
  policy_.widen_params(widened_theta_.data(), widen_);
  if (widen_.share == 1.0) {
    ++widened_steps_;
    return policy_.sample(widened_theta_.data(), obs, rng_, action_.data());
  }
  const bool explore = rng_.uniform() < widen_.share;
  widened_steps_ += explore ? 1 : 0;
  policy_.sample(explore ? widened_theta_.data() : theta, obs, rng_, action_.data());
  // ln((1 − p) π + p π'), factored by the larger term so neither exponential overflows.
  const double own = std::log1p(-widen_.share) + policy_.log_prob(theta, obs, action_.data());
  const double wide = std::log(widen_.share) + policy_.log_prob(widened_theta_.data(), obs, action_.data());
  const double top = std::max(own, wide);
  return top + std::log(std::exp(own - top) + std::exp(wide - top));
}

void BehaviorActor::begin_batch(TransitionBatch& batch) const {
  const EnvShape& shape = env_->shape();
  batch.actor_id = actor_id_;
  batch.epoch = epoch_;
  batch.observation_dim = static_cast<std::uint32_t>(shape.observation_dim);
  batch.action_dim = static_cast<std::uint32_t>(shape.action_dim);
  batch.num_rewards = static_cast<std::uint32_t>(shape.reward_names.size());
  batch.num_signals = static_cast<std::uint32_t>(shape.signal_names.size());
  batch.clear(next_seq_);
}

void BehaviorActor::step(TransitionBatch& batch) {
  CHORUS_DEMAND(batch.first_seq + batch.size() == next_seq_, "step() into a batch not begun at this actor's step");
  if (next_seq_ == widen_from_) widen_ = pending_widen_;  // widen_behavior(spread, from_step)
  const std::int32_t policy_id = cursor_.policy_at(next_seq_, known_, theta_.data(), initial_theta_.size());
  current_policy_ = policy_id;
  const double* theta = policy_id == kInitialPolicy ? initial_theta_.data() : theta_[static_cast<std::size_t>(policy_id)];
  const std::uint32_t version = policy_id == kInitialPolicy ? 0 : version_[static_cast<std::size_t>(policy_id)];

  const double* obs = env_->observation();
  const std::size_t obs_dim = env_->shape().observation_dim;
  batch.observations.insert(batch.observations.end(), obs, obs + obs_dim);
  const double log_prob = sample_behavior(theta, obs);
  try {
    env_->step(action_.data(), rewards_.data());
  } catch (...) {  // a failing environment (EnvironmentFailure): the batch keeps whole steps only
    batch.observations.resize(batch.observations.size() - obs_dim);
    throw;
  }
  cursor_.observe(rewards_.data());

  batch.actions.insert(batch.actions.end(), action_.begin(), action_.end());
  batch.behavior_prob.push_back(std::exp(log_prob));
  batch.behavior_policy.push_back(policy_id);
  batch.param_version.push_back(version);
  batch.rewards.insert(batch.rewards.end(), rewards_.begin(), rewards_.end());
  const double* signals = env_->signals();
  batch.signals.insert(batch.signals.end(), signals, signals + batch.num_signals);
  ++next_seq_;
}

}  // namespace chorus
