// The multi-task learner process's core (services/learner/task_learner.hpp): one TaskFeed of
// several TaskLearners, one validation per batch, against one plain Learner per task.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "chorus/actor.hpp"
#include "chorus/random.hpp"
#include "task_learner.hpp"

using namespace chorus;

namespace {

/// `batches` batches of `size` fixed-behavior steps of the shipped maze, as an actor sends them.
std::vector<TransitionBatch> fixed_batches(const std::string& text, const Policy& policy, std::size_t batches,
                                           std::size_t size) {
  BehaviorActor actor(make_environment("maze", text, stream_seed(3, 0, Stream::kEnvironment)), policy,
                      BehaviorSchedule::parse("fixed"), stream_seed(3, 0, Stream::kActor));
  std::vector<TransitionBatch> out(batches);
  for (TransitionBatch& b : out) {
    actor.begin_batch(b);
    for (std::size_t i = 0; i < size; ++i) actor.step(b);
    b.actor_id = 7;
    b.epoch = 1;
  }
  return out;
}

dds::EnvSpecMsg spec_of(const std::string& text) {
  dds::EnvSpecMsg spec;
  spec.actor_id = 7;
  spec.epoch = 1;
  spec.shape = env_shape("maze", text);
  spec.config_text = text;
  spec.behavior = "fixed";
  spec.flow = "lossless";
  spec.seed = 3;
  spec.gamma = 0.9;
  return spec;
}

}  // namespace

TEST_CASE("TaskFeed: each task learns what its own Learner learns from the batches, one validation each",
          "[task_feed]") {
  const std::string text = load_env_config({});
  const auto policy = make_policy("maze", text);
  std::vector<TransitionBatch> batches = fixed_batches(text, *policy, 40, 64);
  batches[17].rewards[5] = std::numeric_limits<double>::quiet_NaN();  // refused: every task counts it
  LearnerConfig config;
  config.eval_every = 1000;
  const dds::EnvSpecMsg spec = spec_of(text);
  SharedStream shared(spec, 0, 0);
  TaskFeed feed;
  const std::vector<std::string> tasks{"goal3", "goal0", "goal2"};
  for (const std::string& task : tasks)
    feed.add(std::make_unique<TaskLearner>(config, TaskFiles{task, "", ""}, 1, shared, serve(config, task, spec),
                                           feed.batch(), feed.problem(), nullptr, true));
  for (const TransitionBatch& b : batches) {
    feed.batch() = b;
    feed.on_batch();
  }
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const ServedSpec served = serve(config, tasks[k], spec);
    Learner alone(*served.policy, served.task, spec.shape.reward_names.size(), served.options);
    for (const TransitionBatch& b : batches) (void)alone.consume(b, spec.shape);
    const Learner& fed = feed.tasks()[k]->learner();
    CHECK(fed.task() == static_cast<std::size_t>(spec.shape.task_index(tasks[k])));
    CHECK(fed.counters().bad_batches == 1);
    CHECK(fed.counters().steps_trained == alone.counters().steps_trained);
    CHECK(fed.next_seq() == 40 * 64);
    REQUIRE(fed.theta().size() == alone.theta().size());
    for (std::size_t i = 0; i < alone.theta().size(); ++i) REQUIRE(fed.theta()[i] == alone.theta()[i]);
  }
  CHECK(feed.next_seq() == 40 * 64);
}

TEST_CASE("TaskFeed::on_batches: groups fed task by task teach each task what batch by batch does", "[task_feed]") {
  const std::string text = load_env_config({});
  const auto policy = make_policy("maze", text);
  std::vector<TransitionBatch> batches = fixed_batches(text, *policy, 40, 64);
  batches[17].rewards[5] = std::numeric_limits<double>::quiet_NaN();  // refused inside a group
  LearnerConfig config;
  config.eval_every = 700;  // cadence boundaries inside batches and groups
  const dds::EnvSpecMsg spec = spec_of(text);
  const std::vector<std::string> tasks{"goal3", "goal0", "goal2"};
  const auto make_feed = [&](SharedStream& shared, TaskFeed& feed) {
    for (const std::string& task : tasks)
      feed.add(std::make_unique<TaskLearner>(config, TaskFiles{task, "", ""}, 1, shared, serve(config, task, spec),
                                             feed.batch(), feed.problem(), nullptr, true));
  };
  SharedStream one_shared(spec, 0, 0), grouped_shared(spec, 0, 0);
  TaskFeed one, grouped;
  make_feed(one_shared, one);
  make_feed(grouped_shared, grouped);
  for (const TransitionBatch& b : batches) {
    one.batch() = b;
    one.on_batch();
  }
  std::vector<TransitionBatch> group(16);
  for (std::size_t first = 0, size = 1; first < batches.size(); first += size, size = size % 7 + 1) {
    const std::size_t count = std::min(size, batches.size() - first);  // groups of 1, 2, ..., 7, 1, ...
    std::copy(batches.begin() + first, batches.begin() + first + count, group.begin());
    grouped.on_batches(group, count);
    for (std::size_t i = 0; i < count; ++i) CHECK(group[i].first_seq == batches[first + i].first_seq);
  }
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const Learner& a = one.tasks()[k]->learner();
    const Learner& b = grouped.tasks()[k]->learner();
    CHECK(b.counters().bad_batches == 1);
    CHECK(b.counters().steps_trained == a.counters().steps_trained);
    CHECK(b.next_seq() == 40 * 64);
    REQUIRE(b.theta() == a.theta());
  }
}

TEST_CASE("LearnerConfig::task_files: one task keeps its files, several get DIR/TASK and the {task} pattern",
          "[task_feed]") {
  LearnerConfig one;
  one.task = "goal1";
  one.out = "o";
  one.checkpoint = "c/{task}.ckpt";
  REQUIRE(one.task_files().size() == 1);
  CHECK(one.task_files()[0].out == "o");
  CHECK(one.task_files()[0].checkpoint == "c/goal1.ckpt");
  CHECK(one.label() == "goal1");
  LearnerConfig several = one;
  several.task = "goal2,goal0,goal1";
  const std::vector<TaskFiles> files = several.task_files();
  REQUIRE(files.size() == 3);
  CHECK(files[1].task == "goal0");
  CHECK(files[1].out == "o/goal0");
  CHECK(files[1].checkpoint == "c/goal0.ckpt");
  CHECK(several.label() == "goal2+2");
  several.checkpoint = "c/one.ckpt";
  CHECK_THROWS_WITH(several.task_files(), Catch::Contains("--checkpoint c/one.ckpt") && Catch::Contains("{task}"));
  several.checkpoint.clear();
  several.task = "goal0,goal0";
  CHECK_THROWS_WITH(several.tasks(), Catch::Contains("'goal0' is named twice"));
  several.task = "goal0,no.dots";
  CHECK_THROWS_WITH(several.tasks(), Catch::Contains("no.dots"));
}

TEST_CASE("LearnerConfig::reward_expressions: TASK=EXPR per task, EXPR alone for a single task", "[task_feed]") {
  LearnerConfig one;
  one.task = "far";
  one.rewards = {"state == 17"};  // '==' is no TASK= prefix
  CHECK(one.reward_expressions() == std::map<std::string, std::string>{{"far", "state == 17"}});
  one.rewards = {"far=state==17"};
  CHECK(one.reward_expressions() == std::map<std::string, std::string>{{"far", "state==17"}});
  LearnerConfig two;
  two.task = "goal1,far,enter";
  two.rewards = {"enter=next_state == 17", "far=100 * (state == 17 && action == 1)"};
  CHECK(two.reward_expressions() == std::map<std::string, std::string>{
                                        {"enter", "next_state == 17"}, {"far", "100 * (state == 17 && action == 1)"}});
  two.rewards = {"state == 3"};
  CHECK_THROWS_WITH(two.reward_expressions(), Catch::Contains("--reward 'state == 3': expected TASK=EXPR") &&
                                                  Catch::Contains("(goal1, far, enter)"));
  two.rewards = {"far=1", "other=2"};
  CHECK_THROWS_WITH(two.reward_expressions(), Catch::Contains("--reward 'other=2': expected TASK=EXPR"));
  two.rewards = {"far=1", "far=2"};
  CHECK_THROWS_WITH(two.reward_expressions(), Catch::Contains("task 'far' has a --reward already"));
  two.rewards = {"far= "};
  CHECK_THROWS_WITH(two.reward_expressions(), Catch::Contains("--reward 'far= ': an empty expression"));
  one.rewards = {"1", "2"};
  CHECK_THROWS_WITH(one.reward_expressions(), Catch::Contains("expected TASK=EXPR"));
}

TEST_CASE("TaskFeed: two --reward tasks in one feed learn what each learns alone", "[task_feed]") {
  const std::string text = load_env_config({});
  const auto policy = make_policy("maze", text);
  const std::vector<TransitionBatch> batches = fixed_batches(text, *policy, 20, 64);
  const dds::EnvSpecMsg spec = spec_of(text);
  SharedStream shared(spec, 0, 0);
  LearnerConfig config;
  config.eval_every = 1000;
  config.task = "goal1,far,enter";
  config.rewards = {"far=100 * (state == 17 && action == 1)", "enter=10 * (next_state == 17 && state != 17) + action"};
  TaskFeed feed;
  for (const std::string& task : config.tasks())
    feed.add(std::make_unique<TaskLearner>(config, TaskFiles{task, "", ""}, 1, shared, serve(config, task, spec),
                                           feed.batch(), feed.problem(), nullptr, true));
  for (const TransitionBatch& b : batches) {
    feed.batch() = b;
    feed.on_batch();
  }
  for (std::size_t k = 1; k < 3; ++k) {
    LearnerConfig single;
    single.eval_every = 1000;
    single.task = config.tasks()[k];
    single.rewards = {config.rewards[k - 1].substr(config.rewards[k - 1].find('=') + 1)};
    TaskFeed alone;
    alone.add(std::make_unique<TaskLearner>(single, TaskFiles{single.task, "", ""}, 1, shared,
                                            serve(single, single.task, spec), alone.batch(), alone.problem(), nullptr,
                                            false));
    for (const TransitionBatch& b : batches) {
      alone.batch() = b;
      alone.on_batch();
    }
    const Learner& fed = feed.tasks()[k]->learner();
    const Learner& own = alone.tasks()[0]->learner();
    CHECK(fed.task() == spec.shape.reward_names.size() + k - 1);
    CHECK(fed.counters().steps_trained == 20 * 64);
    CHECK(own.counters().steps_trained == 20 * 64);
    REQUIRE(fed.theta().size() == own.theta().size());
    for (std::size_t i = 0; i < own.theta().size(); ++i) REQUIRE(fed.theta()[i] == own.theta()[i]);
  }
}
