// Test helper: publishes malformed samples on the chorus topics, as a faulty or hostile peer
// would, so that the integration tests can check that the actor and the learners refuse them.
//   chorus_wire_injector params  DOMAIN PROFILES   bad PolicyParams (actor must refuse 5, ignore 1 foreign)
//   chorus_wire_injector batches DOMAIN PROFILES   bad TransitionBatch samples (learners must refuse 3)
//   chorus_wire_injector status  DOMAIN PROFILES   a goal3 LearnerStatus of another build ("0.0.0-injected")
//                                                  every 0.2 s for 30 s (the monitor must warn of mixed versions)
// Exit 0 when every sample was delivered (and, for params, the actor counted each refusal).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "chorus/dds/bus.hpp"

namespace {

using namespace chorus;
using Clock = std::chrono::steady_clock;

template <class Predicate>
bool wait_until(Predicate done, dds::Notifier& notifier, double seconds) {
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  while (Clock::now() < deadline) {
    if (done()) return true;
    notifier.wait_for(std::chrono::milliseconds(20));
  }
  return done();
}

int fail(const std::string& what) {
  std::fprintf(stderr, "chorus_wire_injector: %s\n", what.c_str());
  return 1;
}

/// The latest ActorStatus of one actor, as it arrives.
class ActorStatusWatch {
 public:
  ActorStatusWatch(dds::Participant& participant, dds::Notifier& notifier, std::uint64_t actor_id)
      : reader_(participant.actor_status_reader(&notifier)), actor_id_(actor_id) {}

  /// Takes every sample that has arrived; keeps the actor's latest.
  void poll() {
    dds::ActorStatusMsg s;
    dds::SampleMeta meta;
    while (reader_->take(s, &meta))
      if (meta.valid_data && s.actor_id == actor_id_) {
        status_ = s;
        have_status_ = true;
      }
  }
  bool have_status() const { return have_status_; }
  const dds::ActorStatusMsg& status() const { return status_; }

 private:
  std::unique_ptr<dds::Reader<dds::ActorStatusMsg>> reader_;
  std::uint64_t actor_id_;
  dds::ActorStatusMsg status_;
  bool have_status_ = false;
};

/// Which of the actor's counters a PolicyParams sample must raise.
enum class Count { kAccepted, kRejected, kForeign };

/// One sample to publish, the counter it must raise and what it is.
struct ParamsStep {
  dds::PolicyParamsMsg msg;
  Count count;
  const char* what;
};

/// The samples inject_params publishes, in order: one good, one of another actor's learner, and
/// six the actor must refuse.
std::vector<ParamsStep> params_steps(const dds::EnvSpecMsg& spec) {
  const std::size_t n = spec.shape.num_states * spec.shape.num_actions;
  dds::PolicyParamsMsg good;
  good.task = spec.shape.reward_names.at(1);
  good.actor_id = spec.actor_id;  // bound to the actor's run, as its learners are
  good.epoch = spec.epoch;
  good.learner_id = 0xbad0bad0bad0ULL;
  good.theta.assign(n, 0.0);
  auto bad_length = good;
  bad_length.version = 10;
  bad_length.theta.assign(n + 1, 0.0);
  auto non_finite = good;
  non_finite.version = 11;
  non_finite.theta[3] = std::numeric_limits<double>::quiet_NaN();
  auto infinite = good;
  infinite.version = 15;
  infinite.theta[5] = -std::numeric_limits<double>::infinity();
  good.version = 5;
  auto stale = good;
  stale.version = 3;
  auto unknown = good;
  unknown.task = "no-such-task";
  unknown.version = 12;
  auto foreign = good;  // task 0's parameters in task 1's partition
  foreign.task = spec.shape.reward_names.at(0);
  foreign.version = 13;
  auto other_system = good;  // a learner bound to another actor: ignored, counted as foreign
  other_system.actor_id = spec.actor_id ^ 1;
  other_system.version = 14;
  return {{bad_length, Count::kRejected, "wrong length"},
          {non_finite, Count::kRejected, "NaN"},
          {infinite, Count::kRejected, "-Inf"},
          {good, Count::kAccepted, "good"},
          {stale, Count::kRejected, "stale version"},
          {unknown, Count::kRejected, "another task's name in task 1's partition"},
          {foreign, Count::kRejected, "another task's partition"},
          {other_system, Count::kForeign, "another actor's learner"}};
}

/// The actor's counter of `count` in `status`.
std::uint64_t counter(const dds::ActorStatusMsg& status, Count count) {
  return count == Count::kAccepted   ? status.params_accepted
         : count == Count::kRejected ? status.params_rejected
                                     : status.params_foreign;
}

/// What the actor does with a sample of `count`, as the output says it.
const char* verb(Count count) {
  return count == Count::kAccepted ? "accepted" : count == Count::kRejected ? "refused" : "ignored";
}

/// Publishes params_steps() one at a time, each once the actor has counted the one before.
int inject_params(dds::Participant& participant, const dds::EnvSpecMsg& spec, dds::Notifier& notifier) {
  auto writer = participant.params_writer(spec.shape.reward_names.at(1));
  ActorStatusWatch watch(participant, notifier, spec.actor_id);
  if (!wait_until(
          [&] {
            watch.poll();
            return watch.have_status() && writer->matched() > 0;
          },
          notifier, 20))
    return fail("no actor status / no matched actor");
  for (const ParamsStep& step : params_steps(spec)) {
    watch.poll();
    const auto before = counter(watch.status(), step.count);
    if (!writer->write(step.msg)) return fail(std::string("cannot write ") + step.what);
    // One sample at a time (KEEP_LAST 1 per instance): wait until the actor has counted it.
    const bool counted = wait_until(
        [&] {
          watch.poll();
          return counter(watch.status(), step.count) > before;
        },
        notifier, 20);
    if (!counted) return fail(std::string("the actor has not ") + verb(step.count) + " " + step.what);
    std::printf("%s: %s\n", step.what, verb(step.count));
  }
  return 0;
}

int inject_batches(dds::Participant& participant, const dds::EnvSpecMsg& spec, dds::Notifier& notifier) {
  auto writer = participant.transition_writer(dds::parse_flow_mode(spec.flow));
  if (!wait_until([&] { return writer->matched() > 0; }, notifier, 20)) return fail("no matched learner");
  TransitionBatch good;
  good.actor_id = spec.actor_id;
  good.epoch = spec.epoch;
  good.first_seq = 0;
  good.observation_dim = static_cast<std::uint32_t>(spec.shape.observation_dim);
  good.action_dim = static_cast<std::uint32_t>(spec.shape.action_dim);
  good.num_rewards = static_cast<std::uint32_t>(spec.shape.reward_names.size());
  good.observations = {0.0};
  good.actions = {0.0};
  good.behavior_prob = {0.25};
  good.behavior_policy = {-1};
  good.param_version = {0};
  good.rewards.assign(good.num_rewards, 0.0);
  auto nan_reward = good;
  nan_reward.rewards[0] = std::numeric_limits<double>::quiet_NaN();
  auto bad_prob = good;
  bad_prob.behavior_prob[0] = -0.5;
  auto bad_sizes = good;
  bad_sizes.actions = {0.0, 1.0};
  for (const TransitionBatch* b : {&nan_reward, &bad_prob, &bad_sizes})
    if (!writer->write(*b)) return fail("cannot write a batch");
  if (!writer->wait_for_acknowledgments(std::chrono::seconds(20))) return fail("batches not acknowledged");
  std::printf("3 malformed batches delivered to %d learners\n", writer->matched());
  return 0;
}

}  // namespace

/// Publishes a LearnerStatus of another chorus build for 30 s, as a learner of an older
/// release on the same domain would.
int inject_status(dds::Participant& participant, const dds::EnvSpecMsg& spec, dds::Notifier& notifier) {
  const std::string task = spec.shape.reward_names.back();
  auto writer = participant.learner_status_writer(task);
  dds::LearnerStatusMsg status;
  status.task = task;
  status.learner_id = 42;
  status.mode = "offpolicy";
  status.actor_id = spec.actor_id;
  status.epoch = spec.epoch;
  status.version = "0.0.0-injected";
  const auto end = Clock::now() + std::chrono::seconds(30);
  while (Clock::now() < end) {
    if (!writer->write(status)) return fail("could not write the status");
    notifier.wait_for(std::chrono::milliseconds(200));
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc != 4) return fail("usage: chorus_wire_injector params|batches|status DOMAIN PROFILES");
  const std::string mode = argv[1];
  dds::ParticipantConfig config;
  config.domain = std::stoi(argv[2]);
  config.profiles_file = argv[3];
  config.name = "chorus-wire-injector";
  dds::Participant participant(config);
  dds::Notifier notifier;
  auto spec_reader = participant.env_spec_reader(&notifier);
  dds::EnvSpecMsg spec;
  bool have_spec = false;
  const bool found = wait_until(
      [&] {
        dds::SampleMeta meta;
        while (!have_spec && spec_reader->take(spec, &meta)) have_spec = meta.valid_data;
        return have_spec;
      },
      notifier, 20);
  if (!found) return fail("no actor EnvSpec");
  if (mode == "params") return inject_params(participant, spec, notifier);
  if (mode == "batches") return inject_batches(participant, spec, notifier);
  if (mode == "status") return inject_status(participant, spec, notifier);
  return fail("unknown mode " + mode);
}
