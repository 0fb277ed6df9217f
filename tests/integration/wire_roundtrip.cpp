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
  }
  const TransitionBatch b = round_trip(batch);
  expect(b.actor_id == batch.actor_id && b.epoch == batch.epoch && b.first_seq == batch.first_seq, "batch header");
  expect(b.observation_dim == 3 && b.action_dim == 2 && b.num_rewards == 2, "batch dims");
  expect(same_bits(b.observations, batch.observations) && same_bits(b.actions, batch.actions) &&
             same_bits(b.behavior_prob, batch.behavior_prob) && same_bits(b.rewards, batch.rewards),
         "batch doubles bit for bit");
  expect(b.behavior_policy == batch.behavior_policy && b.param_version == batch.param_version, "batch integers");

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
  const dds::EnvSpecMsg s = round_trip(spec);
  expect(s.actor_id == 42 && s.epoch == 7 && s.shape.name == "maze" && s.shape.num_states == 24 &&
             s.shape.num_actions == 4 && s.shape.reward_names == spec.shape.reward_names &&
             s.config_text == spec.config_text && s.gamma == 0.9 && s.behavior == "task:goal2" &&
             s.switch_every == 500 && s.flow == "realtime" && s.seed == 99 && s.planned_steps == 100000 &&
             s.batch_size == 64,
         "EnvSpec fields");

  // The flat messages: every field (from its CHORUS_*_FIELDS list, so a new field is covered
  // without editing this test) set to a distinct non-default value, and compared after the trip.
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

  if (failures == 0) std::printf("every wire type round-trips through CDR unchanged\n");
  return failures == 0 ? 0 : 1;
}
