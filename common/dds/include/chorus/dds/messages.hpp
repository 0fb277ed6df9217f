#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "chorus/environment.hpp"

namespace chorus::dds {

/// Core twin of wire::EnvSpec: what an actor steps, enough for a learner to build its own
/// copy of the environment and the policy.
struct EnvSpecMsg {
  std::uint64_t actor_id = 0;
  std::uint32_t epoch = 0;
  EnvShape shape;           ///< name, dims, reward channel (= task) names
  std::string config_text;  ///< full environment configuration
  double gamma = 0.9;       ///< discount the run was configured with
  std::string behavior;     ///< BehaviorSchedule::to_string()
  std::uint64_t switch_every = 0;
  std::string flow;                 ///< "lossless" or "realtime"
  std::uint64_t seed = 0;           ///< run seed
  std::uint64_t planned_steps = 0;  ///< 0 = until stopped
  std::uint32_t batch_size = 0;     ///< steps per TransitionBatch sample
};

/// Core twin of wire::EndOfStream: every step with sequence number < total_steps was written.
struct EndOfStreamMsg {
  std::uint64_t actor_id = 0;
  std::uint32_t epoch = 0;
  std::uint64_t total_steps = 0;
};
/// Every field of EndOfStreamMsg, once, as FIELD(name): the wire conversion and the JSON views derive
/// from this list (a new field: the IDL, the struct and this list, then the place that fills it).
#define CHORUS_END_OF_STREAM_FIELDS(FIELD) \
  FIELD(actor_id) \
  FIELD(epoch) \
  FIELD(total_steps)


/// Core twin of wire::PolicyParams: one task learner's θ, and the actor stream it was trained
/// on (the instance is task and actor_id; see idl/chorus.idl).
struct PolicyParamsMsg {
  std::string task;
  std::uint64_t actor_id = 0;  ///< the actor the learner is bound to
  std::uint32_t epoch = 0;     ///< that actor's epoch when θ was taken
  std::uint32_t version = 0;
  std::uint64_t learner_id = 0;
  std::uint64_t steps_trained = 0;
  std::uint64_t stream_seq = 0;     ///< actor steps consumed when θ was taken
  std::uint64_t publish_every = 0;  ///< the learner publishes at least every this many steps
  std::int32_t ownership_strength = 0;  ///< its writer's OWNERSHIP_STRENGTH (the strongest live learner acts)
  std::vector<double> theta;
};
/// Every field of PolicyParamsMsg, once, as FIELD(name): the wire conversion and the JSON views derive
/// from this list (a new field: the IDL, the struct and this list, then the place that fills it).
#define CHORUS_POLICY_PARAMS_FIELDS(FIELD) \
  FIELD(task) \
  FIELD(actor_id) \
  FIELD(epoch) \
  FIELD(version) \
  FIELD(learner_id) \
  FIELD(steps_trained) \
  FIELD(stream_seq) \
  FIELD(publish_every) \
  FIELD(ownership_strength) \
  FIELD(theta)


/// Core twin of wire::LearnerStatus (about 1 Hz per learner).
struct LearnerStatusMsg {
  std::string task;
  std::uint64_t learner_id = 0;
  std::string mode;
  std::string variant;
  std::uint64_t actor_id = 0;
  std::uint32_t epoch = 0;
  std::uint64_t next_seq = 0;
  std::uint64_t lag_steps = 0;
  double steps_per_second = 0.0;
  std::uint64_t transitions_seen = 0;
  std::uint64_t steps_trained = 0;
  std::uint64_t trace_resets = 0;
  std::uint64_t gaps = 0;
  std::uint64_t steps_missed = 0;
  std::uint64_t bad_batches = 0;
  double mean_rho = 0.0;
  double max_rho = 0.0;
  double effective_sample_size = 0.0;
  double avg_reward = 0.0;
  std::uint32_t params_version = 0;
  std::string metric;
  double metric_value = 0.0;
  bool finished = false;
  std::string version;  ///< the sender's build, version_id()
  std::vector<std::uint64_t> stream_actors;       ///< a fleet: the actors whose streams it keeps
  std::vector<std::uint64_t> stream_transitions;  ///< steps received from each (stream_actors' order)
};
/// Every field of LearnerStatusMsg, once, as FIELD(name): the wire conversion and the JSON views derive
/// from this list (a new field: the IDL, the struct and this list, then the place that fills it).
#define CHORUS_LEARNER_STATUS_FIELDS(FIELD) \
  FIELD(task) \
  FIELD(learner_id) \
  FIELD(mode) \
  FIELD(variant) \
  FIELD(actor_id) \
  FIELD(epoch) \
  FIELD(next_seq) \
  FIELD(lag_steps) \
  FIELD(steps_per_second) \
  FIELD(transitions_seen) \
  FIELD(steps_trained) \
  FIELD(trace_resets) \
  FIELD(gaps) \
  FIELD(steps_missed) \
  FIELD(bad_batches) \
  FIELD(mean_rho) \
  FIELD(max_rho) \
  FIELD(effective_sample_size) \
  FIELD(avg_reward) \
  FIELD(params_version) \
  FIELD(metric) \
  FIELD(metric_value) \
  FIELD(finished) \
  FIELD(version) \
  FIELD(stream_actors) \
  FIELD(stream_transitions)


/// Core twin of wire::ActorStatus (about 1 Hz per actor).
struct ActorStatusMsg {
  std::uint64_t actor_id = 0;
  std::uint32_t epoch = 0;
  std::string env_name;
  std::string behavior;
  std::string flow;
  std::uint64_t steps = 0;
  double steps_per_second = 0.0;
  std::int32_t current_policy = -1;
  std::vector<std::string> known_tasks;
  std::uint32_t matched_learners = 0;
  std::uint64_t batches_written = 0;
  std::uint64_t write_failures = 0;
  double blocked_seconds = 0.0;
  std::uint64_t params_accepted = 0;
  std::uint64_t params_rejected = 0;
  std::uint64_t params_foreign = 0;  ///< samples of learners bound to another actor or epoch
  std::vector<double> avg_reward;
  bool finished = false;
  std::string version;  ///< the sender's build, version_id()
};
/// Every field of ActorStatusMsg, once, as FIELD(name): the wire conversion and the JSON views derive
/// from this list (a new field: the IDL, the struct and this list, then the place that fills it).
#define CHORUS_ACTOR_STATUS_FIELDS(FIELD) \
  FIELD(actor_id) \
  FIELD(epoch) \
  FIELD(env_name) \
  FIELD(behavior) \
  FIELD(flow) \
  FIELD(steps) \
  FIELD(steps_per_second) \
  FIELD(current_policy) \
  FIELD(known_tasks) \
  FIELD(matched_learners) \
  FIELD(batches_written) \
  FIELD(write_failures) \
  FIELD(blocked_seconds) \
  FIELD(params_accepted) \
  FIELD(params_rejected) \
  FIELD(params_foreign) \
  FIELD(avg_reward) \
  FIELD(finished) \
  FIELD(version)


/// Core twin of wire::RecorderStatus (about 1 Hz per chorus-record).
struct RecorderStatusMsg {
  std::uint64_t recorder_id = 0;
  std::string state;                ///< "waiting", "recording", "finished" or "failed"
  std::uint64_t actor_id = 0;       ///< the actor followed (0 before its first sample)
  std::uint32_t epoch = 0;
  std::string flow;                 ///< the followed actor's flow mode ("" before its EnvSpec)
  std::string compression;
  std::uint32_t files = 0;          ///< files started so far
  std::string file;                 ///< the file being written
  std::uint64_t bytes_written = 0;  ///< bytes of every file so far
  std::uint64_t messages = 0;       ///< messages written, every channel
  std::vector<std::string> channel_names;
  std::vector<std::uint64_t> channel_messages;  ///< per channel_names
  std::uint64_t steps = 0;          ///< transitions on disk
  std::uint64_t next_seq = 0;       ///< one past the last transition recorded
  double steps_per_second = 0.0;    ///< last status window
  std::uint64_t lag_steps = 0;      ///< the actor's last reported step count minus next_seq
  std::uint64_t gaps = 0;
  std::uint64_t steps_missed = 0;
  double compression_ratio = 0.0;   ///< uncompressed / compressed chunk bytes (0 before a chunk)
  bool finished = false;
  std::string version;              ///< the sender's build, version_id()
};
/// Every field of RecorderStatusMsg, once, as FIELD(name): the wire conversion and the JSON views derive
/// from this list (a new field: the IDL, the struct and this list, then the place that fills it).
#define CHORUS_RECORDER_STATUS_FIELDS(FIELD) \
  FIELD(recorder_id) \
  FIELD(state) \
  FIELD(actor_id) \
  FIELD(epoch) \
  FIELD(flow) \
  FIELD(compression) \
  FIELD(files) \
  FIELD(file) \
  FIELD(bytes_written) \
  FIELD(messages) \
  FIELD(channel_names) \
  FIELD(channel_messages) \
  FIELD(steps) \
  FIELD(next_seq) \
  FIELD(steps_per_second) \
  FIELD(lag_steps) \
  FIELD(gaps) \
  FIELD(steps_missed) \
  FIELD(compression_ratio) \
  FIELD(finished) \
  FIELD(version)


}  // namespace chorus::dds
