// Every wire type survives core -> wire -> CDR bytes -> wire -> core unchanged (no DDS traffic).
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "chorus/dds/bus.hpp"
#include "chorus/dds/wire_codec.hpp"

namespace {

using namespace chorus;
int failures = 0;

void expect(bool ok, const std::string& what) {
  if (!ok) {
    std::fprintf(stderr, "FAIL: %s\n", what.c_str());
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

/// fits_bounded_transitions: batch size times the widest per-step field against the bound.
void check_bounded_fit() {
  dds::EnvSpecMsg spec;
  spec.shape.observation_dim = 3;
  spec.shape.action_dim = 2;
  spec.shape.reward_names = {"forward", "backward"};
  const auto bound = static_cast<std::uint32_t>(dds::transition_sequence_bound());
  spec.batch_size = bound / 3;
  expect(dds::fits_bounded_transitions(spec), "a batch of bound/3 steps of 3 observation doubles fits");
  spec.batch_size = bound / 3 + 1;
  expect(!dds::fits_bounded_transitions(spec), "a batch of bound/3 + 1 steps of 3 observation doubles does not fit");
  spec.shape.reward_names.assign(5, "task");
  spec.batch_size = bound / 5 + 1;
  expect(!dds::fits_bounded_transitions(spec), "5 reward channels: bound/5 + 1 steps do not fit");
  spec.shape.signal_names.assign(13, "signal");  // the crawler's raw signals per step
  spec.batch_size = bound / 13 + 1;
  expect(!dds::fits_bounded_transitions(spec), "13 raw signals: bound/13 + 1 steps do not fit");
  spec.batch_size = bound / 13;
  expect(dds::fits_bounded_transitions(spec), "13 raw signals: bound/13 steps fit");
  spec.batch_size = 0;
  expect(!dds::fits_bounded_transitions(spec), "batch size 0 does not fit");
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

/// decode_without_signals: every field but the raw signals as decode() gives it, the signals
/// skipped (for `steps` steps of `batch`: odd counts shift the CDR alignment of what follows).
void signals_skipped(const TransitionBatch& full, std::size_t steps) {
  TransitionBatch batch = full;
  const auto cut = [steps](auto& v, std::size_t per_step) { v.resize(steps * per_step); };
  cut(batch.observations, batch.observation_dim);
  cut(batch.actions, batch.action_dim);
  cut(batch.behavior_prob, 1);
  cut(batch.behavior_policy, 1);
  cut(batch.param_version, 1);
  cut(batch.rewards, batch.num_rewards);
  cut(batch.signals, batch.num_signals);
  const dds::CdrBytes bytes = dds::encode(batch);
  TransitionBatch lean;
  dds::decode_without_signals(bytes.data(), bytes.size(), lean);
  expect(lean.signals.empty() && lean.num_signals == 0, "decode_without_signals leaves the signals out");
  expect(lean.actor_id == batch.actor_id && lean.first_seq == batch.first_seq && lean.size() == steps &&
             same_bits(lean.observations, batch.observations) && same_bits(lean.actions, batch.actions) &&
             same_bits(lean.behavior_prob, batch.behavior_prob) && same_bits(lean.rewards, batch.rewards) &&
             lean.behavior_policy == batch.behavior_policy && lean.param_version == batch.param_version,
         "decode_without_signals: every other field bit for bit (" + std::to_string(steps) + " steps)");
  dds::CdrBytes older = dds::encode(TransitionBatch(lean));
  older.resize(older.size() - 4);  // an older build's batch: no signals field at all
  TransitionBatch from_older;
  dds::decode_without_signals(older.data(), older.size(), from_older);
  expect(from_older.size() == steps && same_bits(from_older.rewards, batch.rewards),
         "decode_without_signals reads an older build's batch");
}

// Distinct non-default values, by field type; `k` is the field's position in its list.
void fill(std::string& v, int k) { v = "value-" + std::to_string(k) + std::string(300, 'x'); }  // > 255 chars
void fill(std::uint64_t& v, int k) { v = 0xfedcba9876543210ULL + static_cast<std::uint64_t>(k); }
void fill(std::uint32_t& v, int k) { v = 4000000000U + static_cast<std::uint32_t>(k); }
void fill(std::int32_t& v, int k) { v = -7 - k; }
void fill(double& v, int k) { v = -0.1 * (k + 1) + 1e-17; }
void fill(bool& v, int) { v = true; }
void fill(std::vector<double>& v, int k) {
  v.clear();
  for (int i = 0; i < 97; ++i) v.push_back((i - 48) * 0.013 + k + std::numeric_limits<double>::denorm_min() * i);
}
void fill(std::vector<std::string>& v, int k) { v = {"goal0", "task-" + std::to_string(k), ""}; }
void fill(std::vector<std::uint64_t>& v, int k) { v = {0, 1ULL << 63, static_cast<std::uint64_t>(k) + 12345}; }

bool same(const std::vector<double>& a, const std::vector<double>& b) { return same_bits(a, b); }
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
template <class T>
bool same(const T& a, const T& b) {
  return a == b;
}

#define VISIT(field) visit(#field, x.field, y.field);

/// Fills every field of a `Msg` with a non-default value (`fields(a, b, visit)` calls
/// visit(name, a.field, b.field) for each field of the message's list), checks that none is
/// left at its default, round-trips it and compares every field; then, as a negative control,
/// checks that the comparison names a field changed after the trip.
template <class Msg, class Fields>
void check_flat(const char* type, Fields fields) {
  Msg msg;
  int k = 0;
  fields(msg, msg, [&k](const char*, auto& field, auto&) { fill(field, k++); });
  auto differing = [&fields](const Msg& x, const Msg& y) {
    std::vector<std::string> names;
    fields(x, y, [&names](const char* name, const auto& a, const auto& b) {
      if (!same(a, b)) names.push_back(name);
    });
    return names;
  };
  const Msg defaults;
  const std::size_t count = static_cast<std::size_t>(k);
  expect(differing(msg, defaults).size() == count, (std::string(type) + ": a field was left at its default").c_str());
  const Msg back = round_trip(msg);
  for (const std::string& name : differing(back, msg))
    expect(false, (std::string(type) + "." + name + " changed in the round trip").c_str());
  // Negative control: the first field changed after the trip is noticed, by name.
  Msg changed = back;
  std::string first;
  fields(changed, changed, [&first](const char* name, auto& field, auto&) {
    if (first.empty()) {
      fill(field, 1000);
      first = name;
    }
  });
  const std::vector<std::string> noticed = differing(changed, msg);
  expect(noticed.size() == 1 && noticed[0] == first,
         (std::string(type) + ": the comparison missed a changed field").c_str());
  std::printf("%s: %zu fields set, round-tripped and compared\n", type, count);
}

/// A 1000-step batch of 3 observation doubles, 2 actions, 2 rewards and 2 raw signals per
/// step, every header field and many values far from their defaults.
TransitionBatch sample_batch() {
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
  return batch;
}

/// TransitionBatch: bounded CDR, the full round trip, older builds' batches and the signals skipped.
void check_batch() {
  const TransitionBatch batch = sample_batch();
  // The data-sharing variant (every sequence bounded) writes the same CDR as the IDL's type, so
  // recordings and other vendors read it unchanged; a batch fits it up to the bound.
  expect(dds::encode_bounded(batch) == dds::encode(batch), "bounded TransitionBatch CDR == unbounded CDR");
  check_bounded_fit();
  const TransitionBatch b = round_trip(batch);
  expect(b.actor_id == batch.actor_id && b.epoch == batch.epoch && b.first_seq == batch.first_seq, "batch header");
  expect(b.observation_dim == 3 && b.action_dim == 2 && b.num_rewards == 2, "batch dims");
  expect(same_bits(b.observations, batch.observations) && same_bits(b.actions, batch.actions) &&
             same_bits(b.behavior_prob, batch.behavior_prob) && same_bits(b.rewards, batch.rewards),
         "batch doubles bit for bit");
  expect(b.behavior_policy == batch.behavior_policy && b.param_version == batch.param_version, "batch integers");
  expect(b.num_signals == 2 && same_bits(b.signals, batch.signals), "batch signals bit for bit");
  older_builds_decode(batch);
  for (std::size_t steps : {std::size_t{1}, std::size_t{3}, batch.size()}) signals_skipped(batch, steps);
}

/// A maze EnvSpec with every field set.
dds::EnvSpecMsg sample_env_spec() {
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
  return spec;
}

/// EnvSpec: the round trip, and an older build's EnvSpec (no signal names) decodes.
void check_env_spec() {
  dds::EnvSpecMsg spec = sample_env_spec();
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
}

/// The flat messages: every field (from its CHORUS_*_FIELDS list, so a new field is covered
/// without editing this test) set to a distinct non-default value, and compared after the trip.
void check_flat_messages() {
  check_flat<dds::PolicyParamsMsg>("PolicyParams", [](auto& x, auto& y, auto visit) {
    CHORUS_POLICY_PARAMS_FIELDS(VISIT)
  });
  check_flat<dds::EndOfStreamMsg>("EndOfStream", [](auto& x, auto& y, auto visit) {
    CHORUS_END_OF_STREAM_FIELDS(VISIT)
  });
  check_flat<dds::LearnerStatusMsg>("LearnerStatus", [](auto& x, auto& y, auto visit) {
    CHORUS_LEARNER_STATUS_FIELDS(VISIT)
  });
  check_flat<dds::ActorStatusMsg>("ActorStatus", [](auto& x, auto& y, auto visit) {
    CHORUS_ACTOR_STATUS_FIELDS(VISIT)
  });
  check_flat<dds::RecorderStatusMsg>("RecorderStatus", [](auto& x, auto& y, auto visit) {
    CHORUS_RECORDER_STATUS_FIELDS(VISIT)
  });
}

}  // namespace

int main() {
  check_batch();
  check_env_spec();
  check_flat_messages();
  if (failures == 0) std::printf("every wire type round-trips through CDR unchanged\n");
  return failures == 0 ? 0 : 1;
}
