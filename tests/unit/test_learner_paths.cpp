#include <catch2/catch.hpp>
#include <cmath>

#include "chorus/actor.hpp"
#include "chorus/experiment.hpp"
#include "chorus/maze.hpp"
#include "chorus/registry.hpp"

using namespace chorus;

// The Learner skips O(|θ|) work on steps with r = b (scaled vectors, pending steps along an
// unchanged Δθ̄). These tests hold it to a dense implementation of Figure 1 written plainly.

namespace {

/// Figure 1, off-policy, dense, every step touching all of θ.
struct DenseFigure1 {
  const TabularSoftmaxPolicy& policy;
  LearnerOptions options;
  std::vector<double> theta, trace, dbar;
  double L = 0.0, b = 0.0;
  DenseFigure1(const TabularSoftmaxPolicy& p, LearnerOptions o)
      : policy(p), options(o), theta(p.num_params(), 0.0), trace(theta.size(), 0.0), dbar(theta.size(), 0.0),
        b(o.baseline_value) {}
  void step(double obs, double action, double pb, double reward) {
    std::vector<double> probs(policy.num_actions());
    const auto s = static_cast<std::size_t>(obs);
    const auto a = static_cast<std::size_t>(action);
    policy.probabilities(theta.data(), s, probs.data());
    double rho = probs[a] / pb;
    if (options.truncate > 0) rho = std::min(rho, options.truncate);
    const double g = options.gamma;
    L = (1.0 + g * L) * rho;
    for (std::size_t i = 0; i < theta.size(); ++i) {
      double e = 0.0;
      if (i / policy.num_actions() == s) e = (i % policy.num_actions() == a ? 1.0 : 0.0) - probs[i % policy.num_actions()];
      trace[i] = L * e + g * rho * trace[i];
    }
    double norm = 0.0;
    for (std::size_t i = 0; i < theta.size(); ++i) {
      dbar[i] = (reward - b) * trace[i] + g * dbar[i];
      norm += std::fabs(dbar[i]);
    }
    for (std::size_t i = 0; i < theta.size(); ++i) {
      if (options.step == StepRule::kPlain)
        theta[i] += options.alpha * dbar[i];
      else if (norm > 0)
        theta[i] += options.alpha * dbar[i] / norm;
    }
    if (options.baseline == BaselineKind::kAverage) b += options.baseline_rate * (reward - b);
  }
};

/// `steps` maze transitions under the fixed behavior, environment seed `seed`, actions `seed + 1`.
TransitionBatch fixed_maze_stream(int steps, std::uint64_t seed) {
  const std::string text = load_env_config({});
  const auto policy = make_policy("maze", text);
  BehaviorActor actor(make_environment("maze", text, seed), *policy, BehaviorSchedule::parse("fixed"), seed + 1);
  TransitionBatch stream;
  actor.begin_batch(stream);
  for (int i = 0; i < steps; ++i) actor.step(stream);
  return stream;
}

double max_abs_difference(const std::vector<double>& x, const std::vector<double>& y) {
  double worst = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::fabs(x[i] - y[i]));
  return worst;
}

}  // namespace

TEST_CASE("Learner equals a dense Figure-1 implementation off-policy, for every variant", "[learner]") {
  const std::string text = load_env_config({});
  const MazeLayout layout = MazeLayout::parse(text, "maze");
  const TabularSoftmaxPolicy policy(layout.num_states(), 4);
  const TransitionBatch stream = fixed_maze_stream(20000, 21);

  struct Variant {
    const char* name;
    LearnerOptions options;
  };
  std::vector<Variant> variants(5);
  variants[0].name = "paper";
  variants[1].name = "truncate 1";
  variants[1].options.truncate = 1.0;
  variants[2].name = "plain step";
  variants[2].options.step = StepRule::kPlain;
  variants[2].options.alpha = 1e-4;
  variants[3].name = "average baseline";
  variants[3].options.baseline = BaselineKind::kAverage;
  variants[4].name = "constant baseline 1 (every step dense)";
  variants[4].options.baseline_value = 1.0;
  for (const Variant& v : variants) {
    for (const std::size_t task : {std::size_t{0}, std::size_t{1}}) {
      INFO(v.name << ", task " << task);
      Learner learner(policy, task, 4, v.options);
      DenseFigure1 dense(policy, v.options);
      for (std::size_t i = 0; i < stream.size(); ++i) {
        learner.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                     stream.behavior_policy[i]);
        dense.step(stream.observation(i)[0], stream.action(i)[0], stream.behavior_prob[i], stream.reward(i)[task]);
        if (i == 5000) CHECK(max_abs_difference(learner.trace(), dense.trace) < 1e-9);
      }
      CHECK(max_abs_difference(learner.theta(), dense.theta) < 1e-8);
      CHECK(max_abs_difference(learner.averaged_update(), dense.dbar) < 1e-8);
      CHECK(learner.likelihood_ratio() == Approx(dense.L).epsilon(1e-9));
      CHECK(learner.theta() != std::vector<double>(policy.num_params(), 0.0));
    }
  }
}

TEST_CASE("the in-process actor sees the learners' current parameters at every step", "[learner][experiment]") {
  // run_trial lets the actor read θ storage synced only where it looks; a loop that refreshes
  // all of θ before every step must produce the same stream and parameters (up to rounding).
  ExperimentConfig config;
  config.steps = 5000;
  config.eval_every = 5000;
  config.seed = 4;
  TrialResult fast = run_trial(config, Method::parse("switching", 500), 0, [](const CurveRow&) {});

  const std::string text = load_env_config({});
  const auto policy = make_policy("maze", text);
  BehaviorActor actor(make_environment("maze", text, stream_seed(4, 0, Stream::kEnvironment)), *policy,
                      BehaviorSchedule::parse("switching", 500), stream_seed(4, 0, Stream::kActor));
  std::vector<Learner> learners;
  for (std::size_t k = 0; k < 4; ++k) learners.emplace_back(*policy, k, 4, config.learner);
  TransitionBatch batch;
  for (std::uint64_t t = 0; t < config.steps; ++t) {
    for (std::size_t k = 0; k < 4; ++k) actor.set_params(k, learners[k].theta().data(), 0);  // full refresh
    actor.begin_batch(batch);
    actor.step(batch);
    for (Learner& l : learners)
      l.step(batch.observation(0), batch.action(0), batch.behavior_prob[0], batch.reward(0), batch.behavior_policy[0]);
  }
  for (std::size_t k = 0; k < 4; ++k) {
    INFO("task " << k);
    CHECK(max_abs_difference(fast.final_theta[k], learners[k].theta()) < 1e-9);
  }
}

TEST_CASE("reading theta never changes later numbers", "[learner]") {
  const std::string text = load_env_config({});
  const auto policy = make_policy("maze", text);
  const TransitionBatch stream = fixed_maze_stream(20000, 31);
  Learner quiet(*policy, 3, 4, LearnerOptions{});
  Learner curious(*policy, 3, 4, LearnerOptions{});
  double sum = 0.0;
  for (std::size_t i = 0; i < stream.size(); ++i) {
    quiet.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
               stream.behavior_policy[i]);
    curious.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                 stream.behavior_policy[i]);
    if (i % 7 == 0) {
      sum += curious.theta()[i % 96] + curious.trace()[0] + curious.averaged_update()[0];
      (void)curious.state();
    }
  }
  CHECK(std::isfinite(sum));
  CHECK(quiet.theta() == curious.theta());  // bit for bit
  CHECK(quiet.trace() == curious.trace());
}

TEST_CASE("consuming a batch in pieces equals consuming it whole, bit for bit", "[learner]") {
  const std::string text = load_env_config({});
  const auto policy = make_policy("maze", text);
  const auto env = make_environment("maze", text, 41);
  const TransitionBatch batch = fixed_maze_stream(5000, 41);
  Learner whole(*policy, 2, 4, LearnerOptions{});
  Learner pieces(*policy, 2, 4, LearnerOptions{});
  REQUIRE(whole.consume(batch, env->shape()) == BatchProblem::kOk);
  REQUIRE(pieces.check(batch, env->shape()) == BatchProblem::kOk);
  for (std::size_t begin = 0, piece = 1; begin < batch.size(); begin += piece, piece = piece * 3 % 997 + 1)
    pieces.consume_steps(batch, begin, std::min(batch.size(), begin + piece));
  CHECK(pieces.theta() == whole.theta());
  CHECK(pieces.next_seq() == 5000);
  CHECK(pieces.counters().transitions_seen == 5000);
  CHECK(pieces.counters().gaps == 0);
  CHECK(pieces.counters().duplicates == 0);
}
