#include "wire_json.hpp"

#include "chorus/dds/message_json.hpp"
#include "convert.hpp"

namespace chorus::monitor {
namespace {

nlohmann::json number(double value) { return dds::json_number(value); }
nlohmann::json numbers(const std::vector<double>& values) { return dds::json_numbers(values); }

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

// The flat messages through their core twins: one field list each (messages.hpp).
template <class Msg, class Wire>
nlohmann::json via_twin(const Wire& sample) {
  Msg msg;
  dds::from_wire(sample, msg);
  return dds::fields_json(msg);
}

nlohmann::json to_json(const chorus::wire::EndOfStream& s) { return via_twin<dds::EndOfStreamMsg>(s); }
nlohmann::json to_json(const chorus::wire::PolicyParams& s) { return via_twin<dds::PolicyParamsMsg>(s); }
nlohmann::json to_json(const chorus::wire::LearnerStatus& s) { return via_twin<dds::LearnerStatusMsg>(s); }
nlohmann::json to_json(const chorus::wire::ActorStatus& s) { return via_twin<dds::ActorStatusMsg>(s); }
nlohmann::json to_json(const chorus::wire::RecorderStatus& s) { return via_twin<dds::RecorderStatusMsg>(s); }

}  // namespace chorus::monitor
