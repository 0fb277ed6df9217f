#include "convert.hpp"

#include <cstddef>

namespace chorus::dds {

void to_wire(const EnvSpecMsg& in, wire::EnvSpec& out) {
  out.actor_id(in.actor_id);
  out.epoch(in.epoch);
  out.env_name(in.shape.name);
  out.config_text(in.config_text);
  out.observation_dim(static_cast<std::uint32_t>(in.shape.observation_dim));
  out.num_states(static_cast<std::uint32_t>(in.shape.num_states));
  out.action_dim(static_cast<std::uint32_t>(in.shape.action_dim));
  out.num_actions(static_cast<std::uint32_t>(in.shape.num_actions));
  out.reward_names(in.shape.reward_names);
  out.gamma(in.gamma);
  out.behavior(in.behavior);
  out.switch_every(in.switch_every);
  out.flow(in.flow);
  out.seed(in.seed);
  out.planned_steps(in.planned_steps);
  out.batch_size(in.batch_size);
}

void from_wire(const wire::EnvSpec& in, EnvSpecMsg& out) {
  out.actor_id = in.actor_id();
  out.epoch = in.epoch();
  out.shape.name = in.env_name();
  out.config_text = in.config_text();
  out.shape.observation_dim = in.observation_dim();
  out.shape.num_states = in.num_states();
  out.shape.action_dim = in.action_dim();
  out.shape.num_actions = in.num_actions();
  out.shape.reward_names = in.reward_names();
  out.gamma = in.gamma();
  out.behavior = in.behavior();
  out.switch_every = in.switch_every();
  out.flow = in.flow();
  out.seed = in.seed();
  out.planned_steps = in.planned_steps();
  out.batch_size = in.batch_size();
}

void to_wire(const TransitionBatch& in, wire::TransitionBatch& out) {
  out.actor_id(in.actor_id);
  out.epoch(in.epoch);
  out.first_seq(in.first_seq);
  out.observation_dim(in.observation_dim);
  out.action_dim(in.action_dim);
  out.num_rewards(in.num_rewards);
  out.observations().assign(in.observations.begin(), in.observations.end());
  out.actions().assign(in.actions.begin(), in.actions.end());
  out.behavior_prob().assign(in.behavior_prob.begin(), in.behavior_prob.end());
  out.behavior_policy().assign(in.behavior_policy.begin(), in.behavior_policy.end());
  out.param_version().assign(in.param_version.begin(), in.param_version.end());
  out.rewards().assign(in.rewards.begin(), in.rewards.end());
}

void from_wire(const wire::TransitionBatch& in, TransitionBatch& out) {
  out.actor_id = in.actor_id();
  out.epoch = in.epoch();
  out.first_seq = in.first_seq();
  out.observation_dim = in.observation_dim();
  out.action_dim = in.action_dim();
  out.num_rewards = in.num_rewards();
  out.observations.assign(in.observations().begin(), in.observations().end());
  out.actions.assign(in.actions().begin(), in.actions().end());
  out.behavior_prob.assign(in.behavior_prob().begin(), in.behavior_prob().end());
  out.behavior_policy.assign(in.behavior_policy().begin(), in.behavior_policy().end());
  out.param_version.assign(in.param_version().begin(), in.param_version().end());
  out.rewards.assign(in.rewards().begin(), in.rewards().end());
}

void to_wire(const EndOfStreamMsg& in, wire::EndOfStream& out) {
  out.actor_id(in.actor_id);
  out.epoch(in.epoch);
  out.total_steps(in.total_steps);
}

void from_wire(const wire::EndOfStream& in, EndOfStreamMsg& out) {
  out.actor_id = in.actor_id();
  out.epoch = in.epoch();
  out.total_steps = in.total_steps();
}

void to_wire(const PolicyParamsMsg& in, wire::PolicyParams& out) {
  out.task(in.task);
  out.version(in.version);
  out.learner_id(in.learner_id);
  out.steps_trained(in.steps_trained);
  out.stream_seq(in.stream_seq);
  out.publish_every(in.publish_every);
  out.theta().assign(in.theta.begin(), in.theta.end());
}

void from_wire(const wire::PolicyParams& in, PolicyParamsMsg& out) {
  out.task = in.task();
  out.version = in.version();
  out.learner_id = in.learner_id();
  out.steps_trained = in.steps_trained();
  out.stream_seq = in.stream_seq();
  out.publish_every = in.publish_every();
  out.theta.assign(in.theta().begin(), in.theta().end());
}

void to_wire(const LearnerStatusMsg& in, wire::LearnerStatus& out) {
  out.task(in.task);
  out.learner_id(in.learner_id);
  out.mode(in.mode);
  out.variant(in.variant);
  out.actor_id(in.actor_id);
  out.epoch(in.epoch);
  out.next_seq(in.next_seq);
  out.lag_steps(in.lag_steps);
  out.steps_per_second(in.steps_per_second);
  out.transitions_seen(in.transitions_seen);
  out.steps_trained(in.steps_trained);
  out.trace_resets(in.trace_resets);
  out.gaps(in.gaps);
  out.steps_missed(in.steps_missed);
  out.bad_batches(in.bad_batches);
  out.mean_rho(in.mean_rho);
  out.max_rho(in.max_rho);
  out.effective_sample_size(in.effective_sample_size);
  out.avg_reward(in.avg_reward);
  out.params_version(in.params_version);
  out.metric(in.metric);
  out.metric_value(in.metric_value);
  out.finished(in.finished);
}

void from_wire(const wire::LearnerStatus& in, LearnerStatusMsg& out) {
  out.task = in.task();
  out.learner_id = in.learner_id();
  out.mode = in.mode();
  out.variant = in.variant();
  out.actor_id = in.actor_id();
  out.epoch = in.epoch();
  out.next_seq = in.next_seq();
  out.lag_steps = in.lag_steps();
  out.steps_per_second = in.steps_per_second();
  out.transitions_seen = in.transitions_seen();
  out.steps_trained = in.steps_trained();
  out.trace_resets = in.trace_resets();
  out.gaps = in.gaps();
  out.steps_missed = in.steps_missed();
  out.bad_batches = in.bad_batches();
  out.mean_rho = in.mean_rho();
  out.max_rho = in.max_rho();
  out.effective_sample_size = in.effective_sample_size();
  out.avg_reward = in.avg_reward();
  out.params_version = in.params_version();
  out.metric = in.metric();
  out.metric_value = in.metric_value();
  out.finished = in.finished();
}

void to_wire(const ActorStatusMsg& in, wire::ActorStatus& out) {
  out.actor_id(in.actor_id);
  out.epoch(in.epoch);
  out.env_name(in.env_name);
  out.behavior(in.behavior);
  out.flow(in.flow);
  out.steps(in.steps);
  out.steps_per_second(in.steps_per_second);
  out.current_policy(in.current_policy);
  out.known_tasks(in.known_tasks);
  out.matched_learners(in.matched_learners);
  out.batches_written(in.batches_written);
  out.write_failures(in.write_failures);
  out.blocked_seconds(in.blocked_seconds);
  out.params_accepted(in.params_accepted);
  out.params_rejected(in.params_rejected);
  out.avg_reward(in.avg_reward);
  out.finished(in.finished);
}

void from_wire(const wire::ActorStatus& in, ActorStatusMsg& out) {
  out.actor_id = in.actor_id();
  out.epoch = in.epoch();
  out.env_name = in.env_name();
  out.behavior = in.behavior();
  out.flow = in.flow();
  out.steps = in.steps();
  out.steps_per_second = in.steps_per_second();
  out.current_policy = in.current_policy();
  out.known_tasks = in.known_tasks();
  out.matched_learners = in.matched_learners();
  out.batches_written = in.batches_written();
  out.write_failures = in.write_failures();
  out.blocked_seconds = in.blocked_seconds();
  out.params_accepted = in.params_accepted();
  out.params_rejected = in.params_rejected();
  out.avg_reward = in.avg_reward();
  out.finished = in.finished();
}

}  // namespace chorus::dds
