// BehaviorParams (the actor's acceptance of PolicyParams) and BatchSender (its back-pressure),
// fed plain messages: no DDS traffic, no processes.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "batch_sender.hpp"
#include "behavior_params.hpp"
#include "chorus/registry.hpp"

using namespace chorus;

namespace {

/// A maze actor and the BehaviorParams that feeds it.
struct MazeParams {
  std::string text = load_env_config(EnvOptions{});
  std::unique_ptr<Policy> policy = make_policy("maze", text);
  BehaviorActor actor{make_environment("maze", text, 1), *policy, BehaviorSchedule::parse("switching", 50), 2, 7, 3};
  EnvShape shape = actor.shape();
  BehaviorParams params{shape, policy->num_params(), actor};

  /// A valid sample of task `task` from `learner`.
  dds::PolicyParamsMsg sample(const std::string& task, std::uint64_t learner, std::uint32_t version) const {
    dds::PolicyParamsMsg msg;
    msg.task = task;
    msg.actor_id = actor.actor_id();  // bound to this actor's run
    msg.epoch = actor.epoch();
    msg.learner_id = learner;
    msg.version = version;
    msg.publish_every = 100;
    msg.theta.assign(policy->num_params(), 0.25);
    return msg;
  }
  BehaviorParams::Clock::time_point t0 = BehaviorParams::Clock::now();
  /// Whether another writer of a task is matched when its learner's goes (lost()'s question).
  std::function<bool(const std::string&)> standby = [](const std::string&) { return true; };
  std::function<bool(const std::string&)> no_standby = [](const std::string&) { return false; };

  static dds::SampleMeta from(std::uint64_t publisher) {
    dds::SampleMeta meta;
    meta.publisher = publisher;
    return meta;
  }
};

}  // namespace

TEST_CASE_METHOD(MazeParams, "BehaviorParams: a valid sample puts its task into the schedule", "[behavior_params]") {
  REQUIRE(shape.reward_names.size() >= 2);
  const std::string task = shape.reward_names[1];
  CHECK(params.receive(sample(task, 5, 1), from(50)));
  CHECK(params.known_count() == 1);
  CHECK(params.known_tasks() == std::vector<std::string>{task});
  CHECK(params.version(1) == 1);
  CHECK(params.accepted() == 1);
  CHECK(params.events().size() == 1);
  CHECK(params.events()[0]["event"] == "joined");
}

TEST_CASE_METHOD(MazeParams, "BehaviorParams: stale, short and non-finite samples are refused", "[behavior_params]") {
  const std::string task = shape.reward_names[0];
  REQUIRE(params.receive(sample(task, 5, 3), from(50)));
  CHECK_FALSE(params.receive(sample(task, 5, 3), from(50)));  // the same version again
  CHECK_FALSE(params.receive(sample(task, 5, 2), from(50)));  // older
  dds::PolicyParamsMsg short_theta = sample(task, 5, 4);
  short_theta.theta.pop_back();
  CHECK_FALSE(params.receive(short_theta, from(50)));
  dds::PolicyParamsMsg not_finite = sample(task, 5, 4);
  not_finite.theta[3] = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(params.receive(not_finite, from(50)));
  not_finite.theta[3] = std::numeric_limits<double>::infinity();
  CHECK_FALSE(params.receive(not_finite, from(50)));
  CHECK(params.version(0) == 3);
  CHECK(params.rejected() == 5);
  CHECK(params.receive(sample(task, 5, 4), from(50)));
}

TEST_CASE_METHOD(MazeParams, "BehaviorParams: unknown tasks, foreign partitions and state changes are refused",
                 "[behavior_params]") {
  CHECK_FALSE(params.receive(sample("no_such_task", 5, 1), from(50)));
  const std::string other = shape.reward_names[1];
  dds::SampleMeta misplaced = from(50);
  misplaced.partition_task = &other;
  CHECK_FALSE(params.receive(sample(shape.reward_names[0], 5, 1), misplaced));
  dds::SampleMeta state_change = from(50);
  state_change.valid_data = false;
  CHECK_FALSE(params.receive(sample(shape.reward_names[0], 5, 1), state_change));
  CHECK(params.known_count() == 0);
  CHECK(params.rejected() == 2);  // a state change is no refusal
}

TEST_CASE_METHOD(MazeParams, "BehaviorParams: a second learner of a task takes over from its first version",
                 "[behavior_params]") {
  const std::string task = shape.reward_names[0];
  REQUIRE(params.receive(sample(task, 5, 9), from(50)));
  CHECK(params.receive(sample(task, 6, 1), from(60)));  // another learner: its own version count
  CHECK(params.version(0) == 1);
  CHECK_FALSE(params.receive(sample(task, 6, 1), from(60)));
  params.lost(50, t0, standby);  // the first learner's writer leaving no longer concerns the task
  params.expire(t0 + std::chrono::seconds(10));
  CHECK(params.known_count() == 1);
  CHECK(params.switches() == 1);
}

TEST_CASE_METHOD(MazeParams, "BehaviorParams: a task whose learner is gone leaves the schedule", "[behavior_params]") {
  REQUIRE(params.receive(sample(shape.reward_names[0], 5, 1), from(50)));
  REQUIRE(params.receive(sample(shape.reward_names[1], 6, 1), from(60)));
  params.lost(50, t0, standby);
  params.expire(t0 + std::chrono::milliseconds(1999));  // still waiting for a standby (hand-over 2 s)
  CHECK(params.known_count() == 2);
  params.expire(t0 + std::chrono::seconds(2));
  CHECK(params.known_tasks() == std::vector<std::string>{shape.reward_names[1]});
  CHECK(params.events().back()["event"] == "left");
  CHECK(params.receive(sample(shape.reward_names[0], 5, 1), from(51)));  // back: joins again at any version
  CHECK(params.known_count() == 2);
}

TEST_CASE_METHOD(MazeParams, "BehaviorParams: a task is stale past max-lag, never before its publication period",
                 "[behavior_params]") {
  dds::PolicyParamsMsg msg = sample(shape.reward_names[0], 5, 1);
  msg.stream_seq = 1000;
  REQUIRE(params.receive(msg, from(50)));
  CHECK_FALSE(params.stale(1150, 200, 10));
  CHECK(params.stale(1201, 200, 10));
  CHECK_FALSE(params.stale(1110, 5, 10));  // bound raised to publish_every 100 + batch 10
  CHECK(params.stale(1111, 5, 10));
}

TEST_CASE("BatchSender: lossless retries a refused write until it goes through", "[batch_sender]") {
  int refusals = 2;
  BatchSender sender([&](const TransitionBatch&) { return refusals-- <= 0; }, true);
  TransitionBatch batch;
  batch.first_seq = 40;
  batch.observation_dim = 1;
  batch.num_rewards = 1;
  batch.observations = {0.0, 0.0};
  batch.actions = {0.0, 0.0};
  batch.behavior_prob = {1.0, 1.0};
  batch.behavior_policy = {0, 0};
  batch.param_version = {0, 0};
  batch.rewards = {0.0, 0.0};
  int waits = 0;
  CHECK(sender.send(batch, [&](double) { return ++waits > 0; }));
  CHECK(waits == 2);
  CHECK(sender.write_failures() == 2);
  CHECK(sender.batches_written() == 1);
  CHECK(sender.stream_end() == 40 + batch.size());
}

TEST_CASE("BatchSender: a lossless wait given up leaves the batch out of the stream", "[batch_sender]") {
  BatchSender sender([](const TransitionBatch&) { return false; }, true);
  TransitionBatch batch;
  batch.first_seq = 40;
  batch.behavior_prob = {1.0};
  CHECK_FALSE(sender.send(batch, [](double) { return false; }));
  CHECK(sender.batches_written() == 0);
  CHECK(sender.stream_end() == 0);
}

TEST_CASE("BatchSender: realtime drops a refused batch and moves the stream past it", "[batch_sender]") {
  BatchSender sender([](const TransitionBatch&) { return false; }, false);
  TransitionBatch batch;
  batch.first_seq = 40;
  batch.behavior_prob = {1.0, 1.0, 1.0};
  CHECK(sender.send(batch, [](double) -> bool { FAIL("realtime never waits"); return false; }));
  CHECK(sender.write_failures() == 1);
  CHECK(sender.stream_end() == 43);
}

TEST_CASE_METHOD(MazeParams, "BehaviorParams: learners bound to another actor or epoch are ignored and counted",
                 "[behavior_params]") {
  const std::string task = shape.reward_names[0];
  dds::PolicyParamsMsg other_actor = sample(task, 5, 1);
  other_actor.actor_id = actor.actor_id() + 1;  // another system's actor
  CHECK_FALSE(params.receive(other_actor, from(50)));
  dds::PolicyParamsMsg old_run = sample(task, 5, 2);
  old_run.epoch = actor.epoch() + 1;  // this actor id, another run
  CHECK_FALSE(params.receive(old_run, from(50)));
  CHECK(params.foreign() == 2);
  CHECK(params.rejected() == 0);  // no fault of the sample: counted apart from the malformed
  CHECK(params.known_count() == 0);
  CHECK(params.receive(sample(task, 5, 3), from(50)));  // control: bound to this run, accepted
  CHECK(params.foreign() == 2);
}

TEST_CASE_METHOD(MazeParams, "BehaviorParams: a standby's sample after the learner is gone is a hand-over",
                 "[behavior_params]") {
  const std::string task = shape.reward_names[0];
  REQUIRE(params.receive(sample(task, 5, 7), from(50)));
  params.lost(50, t0, standby);
  params.expire(t0 + std::chrono::seconds(1));
  REQUIRE(params.known_count() == 1);  // still acting on the gone learner's θ
  CHECK_FALSE(params.stale(1000000, 300, 10));  // never waited for while in hand-over
  CHECK(params.receive(sample(task, 6, 3), from(60)));  // the standby: its own, lower version
  CHECK(params.stale(1000000, 300, 10));  // taken over: its θ must be fresh again
  CHECK(params.version(0) == 3);
  CHECK(params.switches() == 1);
  params.expire(t0 + std::chrono::seconds(60));
  CHECK(params.known_count() == 1);  // taken over: no departure
  CHECK(params.events().back()["event"] == "switched");
  params.lost(70, t0, standby);  // a writer that never wrote the task changes nothing
  params.expire(t0 + std::chrono::seconds(60));
  CHECK(params.known_count() == 1);
  params.lost(60, t0, standby);
  params.expire(t0 + std::chrono::seconds(3));  // no standby's sample within the hand-over time: it leaves
  CHECK(params.known_count() == 0);
  CHECK(params.events().back()["event"] == "left");
}

TEST_CASE_METHOD(MazeParams, "BehaviorParams: without another writer of the task it leaves at once",
                 "[behavior_params]") {
  REQUIRE(params.receive(sample(shape.reward_names[0], 5, 1), from(50)));
  params.lost(50, t0, no_standby);
  CHECK(params.known_count() == 0);
  CHECK(params.events().back()["event"] == "left");
}

TEST_CASE_METHOD(MazeParams, "BehaviorParams: a weaker learner's queued sample never takes a live stronger one's task",
                 "[behavior_params]") {
  const std::string task = shape.reward_names[0];
  auto with_strength = [&](std::uint64_t learner, std::uint32_t version, std::int32_t strength) {
    dds::PolicyParamsMsg msg = sample(task, learner, version);
    msg.ownership_strength = strength;
    return msg;
  };
  // The standby (strength 1) acts while the primary is gone ...
  REQUIRE(params.receive(with_strength(6, 639, 1), from(60)));
  // ... the restarted primary (strength 2) takes over ...
  CHECK(params.receive(with_strength(5, 198, 2), from(50)));
  CHECK(params.switches() == 1);
  // ... and a standby sample the reader still had queued is refused: no flapping.
  CHECK_FALSE(params.receive(with_strength(6, 640, 1), from(60)));
  CHECK(params.outranked() == 1);
  CHECK(params.rejected() == 0);  // no fault of the sample
  CHECK(params.switches() == 1);
  CHECK(params.version(0) == 198);
  CHECK(params.receive(with_strength(5, 200, 2), from(50)));  // the primary goes on
  // An equal strength is DDS's choice (it breaks ties): followed.
  CHECK(params.receive(with_strength(7, 3, 2), from(70)));
  CHECK(params.switches() == 2);
  // The followed learner gone: a weaker standby takes over (the hand-over).
  params.lost(70, t0, standby);
  CHECK(params.receive(with_strength(6, 641, 1), from(60)));
  CHECK(params.switches() == 3);
  CHECK(params.outranked() == 1);
}

TEST_CASE_METHOD(MazeParams, "BehaviorParams: lag is the stalest scheduled theta's age in steps", "[behavior_params]") {
  CHECK(params.lag(5000) == 0);  // no task yet
  dds::PolicyParamsMsg first = sample(shape.reward_names[0], 5, 1);
  first.stream_seq = 4000;
  REQUIRE(params.receive(first, from(50)));  // joins at max(stream_seq, next_seq 0) = 4000
  dds::PolicyParamsMsg second = sample(shape.reward_names[1], 6, 1);
  second.stream_seq = 4600;
  REQUIRE(params.receive(second, from(60)));
  CHECK(params.lag(5000) == 1000);  // the older one counts
  CHECK(params.lag(3000) == 0);     // a θ fresher than the step is no lag
  first.version = 2;
  first.stream_seq = 4900;
  REQUIRE(params.receive(first, from(50)));
  CHECK(params.lag(5000) == 400);
  params.lost(60, t0, standby);  // in hand-over: not counted
  CHECK(params.lag(5000) == 100);
}
