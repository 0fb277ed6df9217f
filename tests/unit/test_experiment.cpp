#include <catch2/catch.hpp>

#include "chorus/experiment.hpp"
#include "chorus/maze.hpp"

using namespace chorus;

namespace {

ExperimentConfig small_config(std::uint64_t steps, std::uint64_t seed) {
  ExperimentConfig config;
  config.steps = steps;
  config.trials = 1;
  config.eval_every = steps;
  config.seed = seed;
  return config;
}

std::vector<CurveRow> rows_of(const ExperimentConfig& config, const std::string& method, std::uint64_t trial,
                              TrialResult* result = nullptr) {
  std::vector<CurveRow> rows;
  TrialResult r = run_trial(config, Method::parse(method, config.switch_every), trial,
                            [&](const CurveRow& row) { rows.push_back(row); });
  if (result) *result = r;
  return rows;
}

}  // namespace

TEST_CASE("a trial is a function of its seed and trial index, bit for bit", "[experiment]") {
  const ExperimentConfig config = small_config(3000, 11);
  TrialResult a, b, c, d;
  rows_of(config, "switching", 0, &a);
  rows_of(config, "switching", 0, &b);
  rows_of(config, "switching", 1, &c);
  rows_of(small_config(3000, 12), "switching", 0, &d);
  REQUIRE(a.final_theta == b.final_theta);
  REQUIRE(a.final_theta != c.final_theta);
  REQUIRE(a.final_theta != d.final_theta);
}

TEST_CASE("every method learns every maze task well beyond the random policy", "[experiment]") {
  const ExperimentConfig config = small_config(30000, 3);
  const MazeLayout layout = MazeLayout::load(default_maze_path());
  for (const std::string method : {"switching", "fixed", "onpolicy"}) {
    const std::vector<CurveRow> rows = rows_of(config, method, 0);
    REQUIRE(rows.size() == 2 * layout.num_tasks);  // step 0 and step 30000
    for (std::size_t k = 0; k < layout.num_tasks; ++k) {
      const CurveRow& before = rows[k];
      const CurveRow& after = rows[layout.num_tasks + k];
      CHECK(before.step == 0);
      CHECK(after.step == 30000);
      INFO(method << " " << after.task << ": " << before.value << " -> " << after.value);
      CHECK(after.value > 2.0 * before.value);
      CHECK(after.value < optimal_goal_rate(layout, k) + 1e-9);
    }
  }
}

TEST_CASE("on-policy learners train only on their own quarter of a switching stream", "[experiment]") {
  ExperimentConfig config = small_config(4000, 5);
  TrialResult result;
  rows_of(config, "onpolicy", 0, &result);
  for (std::size_t k = 0; k < result.counters.size(); ++k) {
    const LearnerCounters& counters = result.counters[k];
    CHECK(counters.steps_trained == 1000);
    CHECK(counters.steps_skipped_other == 3000);
    // Slots of 500 steps in turn 0,1,2,3,0,1,2,3: a reset at each return after another
    // policy acted: task 0 once (step 2000), the others twice.
    CHECK(counters.trace_resets == (k == 0 ? 1u : 2u));
  }
  TrialResult offpolicy;
  rows_of(config, "switching", 0, &offpolicy);
  for (const LearnerCounters& counters : offpolicy.counters) CHECK(counters.steps_trained == 4000);
}

TEST_CASE("experiment configuration is validated", "[experiment]") {
  ExperimentConfig config = small_config(100, 1);
  config.methods = {"bogus"};
  CHECK_THROWS_AS(config.validate(), InputError);
  config = small_config(100, 1);
  config.learner.gamma = 1.0;
  CHECK_THROWS_WITH(config.validate(), Catch::Contains("gamma"));
  config = small_config(100, 1);
  config.eval_every = 0;
  CHECK_THROWS_AS(config.validate(), InputError);
}

TEST_CASE("a widened behavior leaves the maze's trials unchanged (the softmax has no spread)", "[experiment][widen]") {
  ExperimentConfig config = small_config(3000, 11);
  TrialResult plain, wide;
  rows_of(config, "switching", 0, &plain);
  config.spread.widen = 3.0;
  rows_of(config, "switching", 0, &wide);
  CHECK(wide.final_theta == plain.final_theta);
  config.spread.widen = 0.9;
  CHECK_THROWS_WITH(config.validate(), Catch::Contains("--behavior-widen 0.9 is out of range [1, 10]"));
}

#ifdef CHORUS_HAVE_BULLET
TEST_CASE("crawler: switching and onpolicy-widened take --behavior-widen, onpolicy ignores it", "[experiment][widen]") {
  ExperimentConfig config = small_config(600, 4);
  config.env.env = "crawler";
  config.env.features = "grid";
  config.eval.rollout_steps = 20;
  auto final_theta = [&](const std::string& method, double widen) {
    config.spread.widen = widen;
    TrialResult result;
    rows_of(config, method, 0, &result);
    return result.final_theta;
  };
  CHECK(final_theta("switching", 2.0) != final_theta("switching", 1.0));
  CHECK(final_theta("onpolicy", 2.0) == final_theta("onpolicy", 1.0));
  CHECK(final_theta("onpolicy-widened", 1.0) == final_theta("onpolicy", 1.0));
  CHECK(final_theta("onpolicy-widened", 2.0) != final_theta("onpolicy", 1.0));
  // from step 600 (the trial's length) it never applies; from 300 the trial differs from both
  config.spread.from = 600;
  CHECK(final_theta("switching", 2.0) == final_theta("switching", 1.0));
  config.spread.from = 300;
  CHECK(final_theta("switching", 2.0) != final_theta("switching", 1.0));
  const std::vector<std::vector<double>> late = final_theta("switching", 2.0);
  config.spread.from = 0;
  CHECK(late != final_theta("switching", 2.0));
  // the floor 0.5 (the initial σ) holds a learner's σ from falling in the behavior: it changes
  // switching and onpolicy-widened only
  config.spread.sigma_floor = 0.5;
  CHECK(final_theta("switching", 1.0) != final_theta("switching", 2.0));
  CHECK(final_theta("onpolicy", 1.0) == final_theta("onpolicy", 2.0));
  CHECK(final_theta("onpolicy-widened", 1.0) != final_theta("onpolicy", 1.0));
  // a share of the steps from the floored behavior: a stream unlike both the floored one and
  // the followed policy's own
  config.spread.explore_share = 0.3;
  const std::vector<std::vector<double>> mixed = final_theta("switching", 1.0);
  config.spread.explore_share = 1.0;
  CHECK(mixed != final_theta("switching", 1.0));
  config.spread.sigma_floor = 0.0;
  CHECK(mixed != final_theta("switching", 1.0));
  config.spread.sigma_floor = 0.6;
  CHECK_THROWS_WITH(config.validate(), Catch::Contains("--behavior-sigma-floor 0.6 is out of range [0, 0.5]"));
  config.spread.sigma_floor = 0.0;
  config.spread.explore_share = 0.3;
  CHECK_THROWS_WITH(config.validate(), Catch::Contains("needs a widened behavior to mix in"));
}
#endif
