// Every wire type survives core -> wire -> CDR bytes -> wire -> core unchanged (no DDS traffic).
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

#include "chorus/dds/bus.hpp"
#include "chorus/dds/wire_codec.hpp"

namespace {

using namespace chorus;
int failures = 0;

void expect(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "FAIL: %s\n", what);
    ++failures;
  }
}

/// `msg` through its CDR bytes (core -> wire -> CDR -> wire -> core).
template <class Msg>
Msg round_trip(const Msg& msg) {
  Msg out;
  try {
    dds::decode(dds::encode(msg), out);
  } catch (const dds::DdsError& e) {
    expect(false, e.what());
  }
  return out;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

/// A batch as an older build wrote it (no signals field at all) decodes with no signals; a
/// batch cut anywhere else still does not decode.
void older_builds_decode(TransitionBatch batch) {
  batch.signals.clear();
  batch.num_signals = 0;
  dds::CdrBytes older = dds::encode(batch);
  older.resize(older.size() - 4);  // the empty signals sequence's length
  TransitionBatch decoded;
  dds::decode(older, decoded);
  expect(decoded.size() == batch.size() && same_bits(decoded.rewards, batch.rewards) && decoded.num_signals == 0 &&
             decoded.signals.empty(),
         "an older build's batch decodes without signals");
  older.resize(older.size() - 100);
  bool refused = false;
  try {
    dds::decode(older, decoded);
  } catch (const dds::DdsError&) {
    refused = true;
  }
  expect(refused, "a batch cut inside its rewards is refused");
}

}  // namespace

int main() {
  TransitionBatch batch;
  batch.actor_id = 0xfedcba9876543210ULL;
  batch.epoch = 4000000000U;
  batch.first_seq = 123456789012ULL;
  batch.observation_dim = 3;
  batch.action_dim = 2;
  batch.num_rewards = 2;
  for (int i = 0; i < 1000; ++i) {
    for (int k = 0; k < 3; ++k) batch.observations.push_back(0.1 * i + k + 1e-17);
    batch.actions.push_back(-i / 7.0);
    batch.actions.push_back(std::numeric_limits<double>::denorm_min() * i);
    batch.behavior_prob.push_back(1.0 / (i + 1));
    batch.behavior_policy.push_back(i % 3 - 1);
    batch.param_version.push_back(static_cast<std::uint32_t>(i * 7));
    batch.rewards.push_back(i % 50 == 0 ? 100.0 : 0.0);
    batch.rewards.push_back(-0.5 * i);
    batch.signals.push_back(i * 0.25);
    batch.signals.push_back(-1.0 / (i + 3));
  }
  batch.num_signals = 2;
  const TransitionBatch b = round_trip(batch);
  expect(b.actor_id == batch.actor_id && b.epoch == batch.epoch && b.first_seq == batch.first_seq, "batch header");
  expect(b.observation_dim == 3 && b.action_dim == 2 && b.num_rewards == 2, "batch dims");
  expect(same_bits(b.observations, batch.observations) && same_bits(b.actions, batch.actions) &&
             same_bits(b.behavior_prob, batch.behavior_prob) && same_bits(b.rewards, batch.rewards),
         "batch doubles bit for bit");
  expect(b.behavior_policy == batch.behavior_policy && b.param_version == batch.param_version, "batch integers");
  expect(b.num_signals == 2 && same_bits(b.signals, batch.signals), "batch signals bit for bit");
  older_builds_decode(batch);

  dds::EnvSpecMsg spec;
  spec.actor_id = 42;
  spec.epoch = 7;
  spec.shape.name = "maze";
  spec.shape.observation_dim = 1;
  spec.shape.num_states = 24;
  spec.shape.action_dim = 1;
  spec.shape.num_actions = 4;
  spec.shape.reward_names = {"goal0", "goal1", "goal2", "goal3"};
  spec.config_text = std::string(5000, '#') + "\ngoal 0 19 S\n";  // longer than fastddsgen's nominal 255
  spec.gamma = 0.9;
  spec.behavior = "task:goal2";
  spec.switch_every = 500;
  spec.flow = "realtime";
  spec.seed = 99;
  spec.planned_steps = 100000;
  spec.batch_size = 64;
  spec.shape.signal_names = {"state", "action"};
  const dds::EnvSpecMsg s = round_trip(spec);
  expect(s.shape.signal_names == spec.shape.signal_names, "EnvSpec signal names");
  spec.shape.signal_names.clear();
  dds::CdrBytes older = dds::encode(spec);
  older.resize(older.size() - 4);  // an older build's EnvSpec ends before the signal names
  dds::EnvSpecMsg from_older;
  dds::decode(older, from_older);
  expect(from_older.config_text == spec.config_text && from_older.batch_size == 64 && from_older.shape.signal_names.empty(),
         "an older build's EnvSpec decodes without signal names");
  expect(s.actor_id == 42 && s.epoch == 7 && s.shape.name == "maze" && s.shape.num_states == 24 &&
             s.shape.num_actions == 4 && s.shape.reward_names == spec.shape.reward_names &&
             s.config_text == spec.config_text && s.gamma == 0.9 && s.behavior == "task:goal2" &&
             s.switch_every == 500 && s.flow == "realtime" && s.seed == 99 && s.planned_steps == 100000 &&
             s.batch_size == 64,
         "EnvSpec fields");

  dds::PolicyParamsMsg params;
  params.task = "goal1";
  params.version = 17;
  params.learner_id = 0xabcdefULL;
  params.steps_trained = 5000;
  params.stream_seq = 5100;
  params.publish_every = 100;
  for (int i = 0; i < 96; ++i) params.theta.push_back((i - 48) * 0.013);
  const dds::PolicyParamsMsg p = round_trip(params);
  expect(p.task == "goal1" && p.version == 17 && p.learner_id == 0xabcdefULL && p.steps_trained == 5000 &&
             p.stream_seq == 5100 && p.publish_every == 100 && same_bits(p.theta, params.theta),
         "PolicyParams fields");

  dds::EndOfStreamMsg eos{42, 7, 100000};
  const dds::EndOfStreamMsg e = round_trip(eos);
  expect(e.actor_id == 42 && e.epoch == 7 && e.total_steps == 100000, "EndOfStream fields");

  dds::LearnerStatusMsg ls;
  ls.task = "goal3";
  ls.learner_id = 5;
  ls.mode = "onpolicy";
  ls.variant = "onpolicy gamma=0.9";
  ls.next_seq = 777;
  ls.gaps = 3;
  ls.steps_missed = 99;
  ls.mean_rho = 1.25;
  ls.metric = "exact_goal_rate";
  ls.metric_value = 83.3;
  ls.finished = true;
  const dds::LearnerStatusMsg l = round_trip(ls);
  expect(l.task == "goal3" && l.mode == "onpolicy" && l.next_seq == 777 && l.gaps == 3 && l.steps_missed == 99 &&
             l.mean_rho == 1.25 && l.metric == "exact_goal_rate" && l.metric_value == 83.3 && l.finished,
         "LearnerStatus fields");

  dds::ActorStatusMsg as;
  as.actor_id = 42;
  as.steps = 1000;
  as.current_policy = -1;
  as.known_tasks = {"goal0", "goal2"};
  as.avg_reward = {0.5, 0.0, 1.5, 0.0};
  as.blocked_seconds = 2.5;
  as.finished = true;
  const dds::ActorStatusMsg a = round_trip(as);
  expect(a.actor_id == 42 && a.steps == 1000 && a.current_policy == -1 && a.known_tasks == as.known_tasks &&
             same_bits(a.avg_reward, as.avg_reward) && a.blocked_seconds == 2.5 && a.finished,
         "ActorStatus fields");

  if (failures == 0) std::printf("every wire type round-trips through CDR unchanged\n");
  return failures == 0 ? 0 : 1;
}
