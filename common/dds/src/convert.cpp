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
  out.signal_names(in.shape.signal_names);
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
  out.shape.signal_names = in.signal_names();
}

namespace {
/// The TransitionBatch fields into either generated type (the IDL's, or its bounded variant).
template <class Wire>
void transition_to_wire(const TransitionBatch& in, Wire& out) {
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
  out.signals().assign(in.signals.begin(), in.signals.end());
}
}  // namespace

void to_wire(const TransitionBatch& in, wire::TransitionBatch& out) { transition_to_wire(in, out); }
void to_wire(const TransitionBatch& in, wire::bounded::TransitionBatch& out) { transition_to_wire(in, out); }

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
  out.signals.assign(in.signals().begin(), in.signals().end());
  const std::size_t steps = in.behavior_prob().size();
  out.num_signals = steps > 0 ? static_cast<std::uint32_t>(in.signals().size() / steps) : 0;
}

// The flat messages: one field list each (messages.hpp), the same names on the wire.
#define CHORUS_TO_WIRE(name) out.name(in.name);
#define CHORUS_FROM_WIRE(name) out.name = in.name();
#define CHORUS_CONVERSIONS(Msg, Wire, FIELDS)                 \
  void to_wire(const Msg& in, wire::Wire& out) { FIELDS(CHORUS_TO_WIRE) } \
  void from_wire(const wire::Wire& in, Msg& out) { FIELDS(CHORUS_FROM_WIRE) }

CHORUS_CONVERSIONS(EndOfStreamMsg, EndOfStream, CHORUS_END_OF_STREAM_FIELDS)
CHORUS_CONVERSIONS(PolicyParamsMsg, PolicyParams, CHORUS_POLICY_PARAMS_FIELDS)
CHORUS_CONVERSIONS(LearnerStatusMsg, LearnerStatus, CHORUS_LEARNER_STATUS_FIELDS)
CHORUS_CONVERSIONS(ActorStatusMsg, ActorStatus, CHORUS_ACTOR_STATUS_FIELDS)
CHORUS_CONVERSIONS(RecorderStatusMsg, RecorderStatus, CHORUS_RECORDER_STATUS_FIELDS)

}  // namespace chorus::dds
