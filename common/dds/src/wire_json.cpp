#include "wire_json.hpp"

#include <cmath>

namespace chorus::monitor {
namespace {

/// JSON has no NaN or infinity: they become null.
nlohmann::json number(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

nlohmann::json numbers(const std::vector<double>& values) {
  nlohmann::json out = nlohmann::json::array();
  for (double v : values) out.push_back(number(v));
  return out;
}

}  // namespace

nlohmann::json to_json(const chorus::wire::EnvSpec& s) {
  return {{"actor_id", s.actor_id()},
          {"epoch", s.epoch()},
          {"env_name", s.env_name()},
          {"config_text", s.config_text()},
          {"observation_dim", s.observation_dim()},
          {"num_states", s.num_states()},
          {"action_dim", s.action_dim()},
          {"num_actions", s.num_actions()},
          {"reward_names", s.reward_names()},
          {"gamma", number(s.gamma())},
          {"behavior", s.behavior()},
          {"switch_every", s.switch_every()},
          {"flow", s.flow()},
          {"seed", s.seed()},
          {"planned_steps", s.planned_steps()},
          {"batch_size", s.batch_size()}};
}

nlohmann::json to_json(const chorus::wire::TransitionBatch& s) {
  return {{"actor_id", s.actor_id()},
          {"epoch", s.epoch()},
          {"first_seq", s.first_seq()},
          {"observation_dim", s.observation_dim()},
          {"action_dim", s.action_dim()},
          {"num_rewards", s.num_rewards()},
          {"observations", numbers(s.observations())},
          {"actions", numbers(s.actions())},
          {"behavior_prob", numbers(s.behavior_prob())},
          {"behavior_policy", s.behavior_policy()},
          {"param_version", s.param_version()},
          {"rewards", numbers(s.rewards())}};
}

nlohmann::json to_json(const chorus::wire::EndOfStream& s) {
  return {{"actor_id", s.actor_id()}, {"epoch", s.epoch()}, {"total_steps", s.total_steps()}};
}

nlohmann::json to_json(const chorus::wire::PolicyParams& s) {
  return {{"task", s.task()},
          {"version", s.version()},
          {"learner_id", s.learner_id()},
          {"steps_trained", s.steps_trained()},
          {"stream_seq", s.stream_seq()},
          {"theta", numbers(s.theta())}};
}

nlohmann::json to_json(const chorus::wire::LearnerStatus& s) {
  return {{"task", s.task()},
          {"learner_id", s.learner_id()},
          {"mode", s.mode()},
          {"variant", s.variant()},
          {"actor_id", s.actor_id()},
          {"epoch", s.epoch()},
          {"next_seq", s.next_seq()},
          {"lag_steps", s.lag_steps()},
          {"steps_per_second", number(s.steps_per_second())},
          {"transitions_seen", s.transitions_seen()},
          {"steps_trained", s.steps_trained()},
          {"trace_resets", s.trace_resets()},
          {"gaps", s.gaps()},
          {"steps_missed", s.steps_missed()},
          {"bad_batches", s.bad_batches()},
          {"mean_rho", number(s.mean_rho())},
          {"max_rho", number(s.max_rho())},
          {"effective_sample_size", number(s.effective_sample_size())},
          {"avg_reward", number(s.avg_reward())},
          {"params_version", s.params_version()},
          {"metric", s.metric()},
          {"metric_value", number(s.metric_value())},
          {"finished", s.finished()}};
}

nlohmann::json to_json(const chorus::wire::ActorStatus& s) {
  return {{"actor_id", s.actor_id()},
          {"epoch", s.epoch()},
          {"env_name", s.env_name()},
          {"behavior", s.behavior()},
          {"flow", s.flow()},
          {"steps", s.steps()},
          {"steps_per_second", number(s.steps_per_second())},
          {"current_policy", s.current_policy()},
          {"known_tasks", s.known_tasks()},
          {"matched_learners", s.matched_learners()},
          {"batches_written", s.batches_written()},
          {"write_failures", s.write_failures()},
          {"blocked_seconds", number(s.blocked_seconds())},
          {"params_accepted", s.params_accepted()},
          {"params_rejected", s.params_rejected()},
          {"avg_reward", numbers(s.avg_reward())},
          {"finished", s.finished()}};
}

}  // namespace chorus::monitor
