// chorus-fleet-sim: K actors, each its own maze and seed under the switching behavior, feeding
// one FleetLearner per task in process (docs/fleet.md). Prints T90 per task in total steps and
// in steps per actor (the wall-clock time at a fixed per-actor rate) for each K.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "chorus/actor.hpp"
#include "chorus/cli_options.hpp"
#include "chorus/config_fields.hpp"
#include "chorus/fleet.hpp"
#include "chorus/random.hpp"
#include "chorus/registry.hpp"

namespace {

using chorus::FleetLearner;

/// chorus-fleet-sim's options, listed once (flags and range checks derive from each_field).
struct SimOptions {
  std::string actors = "1,3";
  std::uint64_t steps_per_actor = 40000;
  std::uint64_t batch = 100;
  std::uint64_t eval_every = 1000;
  std::uint64_t switch_every = 500;
  std::uint64_t trials = 3;
  std::uint64_t seed = 1;
  bool mixed = false;

  template <class Self, class Visit>
  static void each_field(Self& c, Visit&& visit) {
    visit(chorus::Field("--actors", "comma-separated fleet sizes K to compare, each in [1, 64]"), c.actors);
    visit(chorus::Field("--steps", "steps per actor").at_least(1), c.steps_per_actor);
    visit(chorus::Field("--batch", "steps of one actor between learner updates").at_least(1), c.batch);
    visit(chorus::Field("--eval-every", "evaluate every task every N total steps (at the end of the round "
                                        "reaching it)").at_least(1),
          c.eval_every);
    visit(chorus::Field("--switch-every", "steps per task of each actor's switching behavior").at_least(1),
          c.switch_every);
    visit(chorus::Field("--trials", "independent trials per K (the curve is their mean)").at_least(1), c.trials);
    visit(chorus::Field("--seed", "base seed"), c.seed);
    visit(chorus::Field("--mixed", "negative control: every actor's batches as one stream, one trace set (the "
                                   "Learner alone)"),
          c.mixed);
  }
};

/// The mean over trials of every task's metric / optimum at each evaluation, for one K.
struct MeanCurve {
  std::vector<std::uint64_t> total_steps;
  std::vector<std::vector<double>> fraction;  // [evaluation][task]
};

/// One trial: `k` actors (trial t, actor a seeded from stream (t * 64 + a)), a round robin of
/// `batch` steps each, every learner refreshed into every actor after each round. Adds the
/// fraction of the optimum at each evaluation to `curve`.
void run_trial(const SimOptions& o, const chorus::LearnerOptions& learner, std::size_t k, std::uint64_t trial,
               MeanCurve& curve) {
  const std::string text = chorus::load_env_config({});
  const auto policy = chorus::make_policy("maze", text);
  const auto evaluator = chorus::make_evaluator("maze", text, *policy, {});
  std::vector<std::unique_ptr<chorus::BehaviorActor>> actors;
  for (std::size_t a = 0; a < k; ++a) {
    const std::uint64_t stream = trial * 64 + a;
    actors.push_back(std::make_unique<chorus::BehaviorActor>(
        chorus::make_environment("maze", text, chorus::stream_seed(o.seed, stream, chorus::Stream::kEnvironment)),
        *policy, chorus::BehaviorSchedule::parse("switching", o.switch_every),
        chorus::stream_seed(o.seed, stream, chorus::Stream::kActor)));
  }
  const std::size_t tasks = actors[0]->shape().reward_names.size();
  std::vector<FleetLearner> learners;
  learners.reserve(tasks);  // the actors keep pointers into the learners' θ copies
  for (std::size_t j = 0; j < tasks; ++j) learners.emplace_back(*policy, j, tasks, learner, k);
  std::vector<chorus::TransitionBatch> batches(k);
  std::uint64_t total = 0, next_eval = o.eval_every;
  for (std::size_t point = 0; total < o.steps_per_actor * k;) {
    for (std::size_t a = 0; a < k; ++a) {
      actors[a]->begin_batch(batches[a]);
      batches[a].actor_id = o.mixed ? 1 : a + 1;
      for (std::uint64_t i = 0; i < o.batch; ++i) actors[a]->step(batches[a]);
      if (o.mixed) batches[a].first_seq = total;  // one stream, numbered in arrival order
      for (FleetLearner& l : learners) l.consume(batches[a], actors[a]->shape());
      total += o.batch;
    }
    for (std::size_t j = 0; j < tasks; ++j) {
      const std::vector<double>& theta = learners[j].learner().theta();  // storage that stays put
      for (auto& actor : actors) actor->set_params(j, theta.data(), 0);
    }
    if (total < next_eval) continue;
    while (next_eval <= total) next_eval += o.eval_every;  // one evaluation, at the round's end
    if (curve.total_steps.size() <= point) {
      curve.total_steps.push_back(total);
      curve.fraction.emplace_back(tasks, 0.0);
    }
    for (std::size_t j = 0; j < tasks; ++j)
      curve.fraction[point][j] += evaluator->evaluate(j, learners[j].learner().theta().data()) /
                                  evaluator->best_possible(j) / static_cast<double>(o.trials);
    ++point;
  }
}

/// T90 of task j: the first evaluation at which the mean curve reaches 90 % of the optimum.
std::string t90_text(const MeanCurve& curve, std::size_t j, std::size_t k) {
  for (std::size_t p = 0; p < curve.total_steps.size(); ++p)
    if (curve.fraction[p][j] >= 0.9)
      return std::to_string(curve.total_steps[p]) + " / " + std::to_string(curve.total_steps[p] / k);
  return "never";
}

int run(const SimOptions& o, const chorus::LearnerOptions& learner) {
  std::vector<std::size_t> sizes;
  for (const std::string& item : chorus::split_commas(o.actors)) {
    const std::optional<long> k = chorus::parse_whole_integer(item);
    if (!k || *k < 1 || *k > 64) throw chorus::InputError("--actors '" + item + "' is not a fleet size in [1, 64]");
    sizes.push_back(static_cast<std::size_t>(*k));
  }
  chorus::check_fields(o);
  std::printf("maze, %s%s, %llu trials, seed %llu, %llu steps per actor, batches of %llu\n", learner.describe().c_str(),
              o.mixed ? ", mixed (one trace set)" : ", per-stream traces",
              static_cast<unsigned long long>(o.trials), static_cast<unsigned long long>(o.seed),
              static_cast<unsigned long long>(o.steps_per_actor), static_cast<unsigned long long>(o.batch));
  std::printf("T90 per task (mean curve), total steps / steps per actor:\n");
  std::printf("%-7s %-16s %-16s %-16s %-16s\n", "actors", "goal0", "goal1", "goal2", "goal3");
  for (const std::size_t k : sizes) {
    MeanCurve curve;
    for (std::uint64_t t = 0; t < o.trials; ++t) run_trial(o, learner, k, t, curve);
    std::printf("%-7zu", k);
    for (std::size_t j = 0; j < curve.fraction.front().size(); ++j) std::printf(" %-16s", t90_text(curve, j, k).c_str());
    std::printf("\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  SimOptions o;
  chorus::LearnerFlags learner_flags;
  CLI::App app{"In-process fleet: K maze actors feeding one FleetLearner per task; T90 for each K.",
               "chorus-fleet-sim"};
  chorus::add_config_flags(app, o);
  chorus::add_learner_flags(app, learner_flags);
  return chorus::run_cli(app, argc, argv, [&] { return run(o, learner_flags.resolve("maze")); });
}
