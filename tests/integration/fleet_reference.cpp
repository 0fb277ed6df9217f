// The in-process reference of integration.fleet_equivalence: the maze actors of a fleet under
// the fixed behavior, regenerated from their seeds exactly as chorus-actor makes them, their
// batches fed to one FleetLearner per task in a given order (the order a chorus-learner logged).
// Prints every task's θ as JSON. Test helper, not installed.
//
//   chorus_fleet_reference --actors ID:SEED,ID:SEED --order FILE --tasks goal0,goal1 --spec-gamma G [learner flags]
//
// FILE: one batch per line, "ACTOR_ID EPOCH FIRST_SEQ SIZE"; each actor's batches must follow
// each other without gap (lossless), from its step 0.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "chorus/actor.hpp"
#include "chorus/cli_options.hpp"
#include "chorus/fleet.hpp"
#include "chorus/random.hpp"
#include "chorus/registry.hpp"

namespace {

struct Options {
  std::string actors;
  std::string order;
  std::string tasks;
  double gamma = 0.9;
};

int run(const Options& o, const chorus::LearnerOptions& options) {
  const std::string text = chorus::load_env_config({});
  const auto policy = chorus::make_policy("maze", text);
  std::map<std::uint64_t, std::unique_ptr<chorus::BehaviorActor>> actors;
  for (const std::string& item : chorus::split_commas(o.actors)) {
    const std::size_t colon = item.find(':');
    if (colon == std::string::npos) throw chorus::InputError("--actors item '" + item + "' is not ID:SEED");
    const std::uint64_t id = std::stoull(item.substr(0, colon));
    const std::uint64_t seed = std::stoull(item.substr(colon + 1));
    actors[id] = std::make_unique<chorus::BehaviorActor>(  // as chorus-actor builds its own (services/actor)
        chorus::make_environment("maze", text, chorus::stream_seed(seed, 0, chorus::Stream::kEnvironment)), *policy,
        chorus::BehaviorSchedule::parse("fixed", 500), chorus::stream_seed(seed, 0, chorus::Stream::kActor), id, 0);
  }
  const chorus::EnvShape shape = actors.begin()->second->shape();
  const std::vector<std::string> tasks = chorus::split_commas(o.tasks);
  std::vector<chorus::FleetLearner> learners;
  learners.reserve(tasks.size());
  for (const std::string& task : tasks) {
    const int index = shape.task_index(task);
    if (index < 0) throw chorus::InputError("--tasks: '" + task + "' is no maze task");
    learners.emplace_back(*policy, static_cast<std::size_t>(index), shape.reward_names.size(), options, 64);
  }
  std::ifstream in(o.order);
  if (!in) throw chorus::InputError("--order " + o.order + ": cannot read the file");
  std::uint64_t id = 0, first_seq = 0, batches = 0;
  std::uint32_t epoch = 0;
  std::size_t size = 0;
  chorus::TransitionBatch batch;
  while (in >> id >> epoch >> first_seq >> size) {
    const auto found = actors.find(id);
    if (found == actors.end()) throw chorus::InputError("--order: actor " + std::to_string(id) + " is not in --actors");
    chorus::BehaviorActor& actor = *found->second;
    if (actor.next_seq() != first_seq)
      throw chorus::InputError("--order: actor " + std::to_string(id) + " batch at " + std::to_string(first_seq) +
                               ", expected " + std::to_string(actor.next_seq()) + " (a gap: not a lossless stream)");
    actor.begin_batch(batch);
    batch.epoch = epoch;
    for (std::size_t i = 0; i < size; ++i) actor.step(batch);
    for (chorus::FleetLearner& l : learners)
      if (l.consume(batch, shape) != chorus::BatchProblem::kOk) throw chorus::InputError("a batch was refused");
    ++batches;
  }
  nlohmann::json out;
  out["batches"] = batches;
  for (std::size_t j = 0; j < tasks.size(); ++j) out["theta"][tasks[j]] = learners[j].learner().theta();
  std::cout << out.dump() << '\n';
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  chorus::LearnerFlags learner_flags;
  CLI::App app{"In-process reference of a fleet's learners (test helper)", "chorus_fleet_reference"};
  app.add_option("--actors", o.actors, "ID:SEED of each actor, comma-separated")->required();
  app.add_option("--order", o.order, "the batches in the order learned: ACTOR EPOCH FIRST_SEQ SIZE per line")
      ->required();
  app.add_option("--tasks", o.tasks, "tasks, comma-separated")->required();
  app.add_option("--spec-gamma", o.gamma, "γ of the actors' EnvSpec (the learners take it from there)")->required();
  chorus::add_learner_flags(app, learner_flags);
  return chorus::run_cli(app, argc, argv, [&] {
    chorus::LearnerOptions options = learner_flags.resolve("maze");
    options.gamma = o.gamma;  // as chorus-learner does without --gamma
    options.validate();
    return run(o, options);
  });
}
