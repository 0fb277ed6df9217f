// The Python environment's family (python_env.hpp): its description, the learners'
// weighted importance sampling estimate against a dense reference and where it is exact, and
// BehaviorActor's whole-steps-only batch when an environment fails.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "chorus/actor.hpp"
#include "chorus/python_env.hpp"
#include "chorus/random.hpp"
#include "chorus/tabular.hpp"

using namespace chorus;

namespace {

const std::string kGrid = R"({"name": "Grid", "observation": {"discrete": 6}, "action": {"discrete": 3},
                              "tasks": ["a", "b"]})";

std::vector<double> random_theta(std::size_t n, Rng& rng, double scale) {
  std::vector<double> theta(n);
  for (double& t : theta) t = scale * (2.0 * rng.uniform() - 1.0);
  return theta;
}

/// One recorded step: state, action, behavior probability, the two rewards.
struct Step {
  double state, action, behavior_prob;
  double rewards[2];
};

/// Steps drawn from the softmax of `behavior_theta`, rewards uniform in [0, 1).
std::vector<Step> record(const TabularSoftmaxPolicy& policy, const std::vector<double>& behavior_theta, std::size_t n,
                         Rng& rng) {
  std::vector<Step> steps(n);
  for (Step& s : steps) {
    s.state = static_cast<double>(rng.uniform_int(policy.num_states()));
    s.behavior_prob = std::exp(policy.sample(behavior_theta.data(), &s.state, rng, &s.action));
    s.rewards[0] = rng.uniform();
    s.rewards[1] = rng.uniform();
  }
  return steps;
}

/// Dense reference: Σ ρ r / Σ ρ over `steps[from..]`, ρ = exp θ_a / Σ_k exp θ_k over b.
double dense_wis(const std::vector<Step>& steps, std::size_t from, const std::vector<double>& theta,
                 std::size_t actions, std::size_t task) {
  double weighted = 0.0, total = 0.0;
  for (std::size_t i = from; i < steps.size(); ++i) {
    const std::size_t row = static_cast<std::size_t>(steps[i].state) * actions;
    double z = 0.0;
    for (std::size_t k = 0; k < actions; ++k) z += std::exp(theta[row + k]);
    const double rho = std::exp(theta[row + static_cast<std::size_t>(steps[i].action)]) / z / steps[i].behavior_prob;
    weighted += rho * steps[i].rewards[task];
    total += rho;
  }
  return weighted / total;
}

}  // namespace

TEST_CASE("python env: the description gives the shapes and refuses what no policy supports", "[python_env]") {
  const EnvShape shape = python_env_shape(kGrid);
  CHECK(shape.name == "python");
  CHECK(shape.num_states == 6);
  CHECK(shape.num_actions == 3);
  CHECK(shape.reward_names == std::vector<std::string>{"a", "b"});
  CHECK(env_shape("python", kGrid).num_states == 6);
  // A Box observation (feature vector) with Discrete actions: the linear softmax policy.
  const std::string box = R"({"observation": {"box": [3]}, "action": {"discrete": 2}, "tasks": ["a"]})";
  const EnvShape features = python_env_shape(box);
  CHECK(features.num_states == 0);
  CHECK(features.observation_dim == 3);
  CHECK(features.num_actions == 2);
  CHECK(make_policy("python", box)->num_params() == 2 * (3 + 1));
  CHECK(make_policy("python", kGrid)->num_params() == 6 * 3);
  // A Box action needs its bounds (test_linear_gaussian_policy.cpp has the rest).
  CHECK_THROWS_WITH(python_env_shape(R"({"observation": {"box": [3]}, "action": {"box": [2]}, "tasks": ["a"]})"),
                    Catch::Contains("action_space Box of shape [2] has low missing"));
  CHECK_THROWS_WITH(python_env_shape(R"({"observation": {"box": [2, 2]}, "action": {"discrete": 2}, "tasks": ["a"]})"),
                    Catch::Contains("Box of shape [2,2]") && Catch::Contains("shape (D,)"));
  CHECK_THROWS_WITH(python_env_shape(R"({"observation": {"ring": 3}, "action": {"discrete": 2}, "tasks": ["a"]})"),
                    Catch::Contains("observation_space {\"ring\":3}") && Catch::Contains("Box observation"));
  CHECK_THROWS_WITH(python_env_shape(R"({"observation": {"discrete": 4}, "action": {"discrete": 65}, "tasks": ["a"]})"),
                    Catch::Contains("at most 64 actions"));
  CHECK_THROWS_WITH(python_env_shape(R"({"observation": {"discrete": 4}, "action": {"discrete": 2}, "tasks": ["a", "a"]})"),
                    Catch::Contains("appears twice"));
  CHECK_THROWS_WITH(python_env_shape("{oops"), Catch::Contains("not JSON"));
  CHECK_THROWS_WITH(make_environment("python", kGrid, 0), Catch::Contains("cannot be simulated here"));
  CHECK_THROWS_AS(load_env_config(EnvOptions{"python", "", "broad", ""}), InputError);
}

TEST_CASE("python env: the WIS estimate equals the dense reference over the last window steps", "[python_env]") {
  const EnvShape shape = python_env_shape(kGrid);
  const std::unique_ptr<Policy> policy = make_policy("python", kGrid);
  const auto& tabular = dynamic_cast<const TabularSoftmaxPolicy&>(*policy);
  EvalOptions options;
  options.rollout_steps = 50;
  const std::unique_ptr<Evaluator> estimator = make_evaluator("python", kGrid, *policy, options);
  CHECK(estimator->metric() == "wis_avg_reward");
  CHECK(std::isnan(estimator->evaluate(0, policy->initial_params().data())));  // no step yet

  Rng rng(16);
  const std::vector<double> behavior = random_theta(policy->num_params(), rng, 1.0);
  const std::vector<Step> steps = record(tabular, behavior, 137, rng);  // the ring wraps twice
  for (const Step& s : steps) estimator->observe(&s.state, &s.action, s.behavior_prob, s.rewards);
  for (double scale : {0.0, 0.5, 3.0, 40.0}) {  // 40: weights far beyond exp's range unless scaled
    const std::vector<double> theta = random_theta(policy->num_params(), rng, scale);
    for (std::size_t task : {0u, 1u})
      CHECK(estimator->evaluate(task, theta.data()) ==
            Approx(dense_wis(steps, steps.size() - 50, theta, shape.num_actions, task)).epsilon(1e-12));
  }
}

TEST_CASE("python env: the WIS estimate is exact where the answer is known", "[python_env]") {
  const std::unique_ptr<Policy> policy = make_policy("python", kGrid);
  const auto& tabular = dynamic_cast<const TabularSoftmaxPolicy&>(*policy);
  WisEstimator estimator(*policy, python_env_shape(kGrid), 1000);
  Rng rng(7);
  const std::vector<double> behavior = random_theta(policy->num_params(), rng, 2.0);
  std::vector<Step> steps = record(tabular, behavior, 400, rng);
  double mean = 0.0;
  for (Step& s : steps) {
    s.rewards[1] = 0.25;  // task 1: the same reward at every step
    estimator.observe(&s.state, &s.action, s.behavior_prob, s.rewards);
    mean += s.rewards[0] / 400.0;
  }
  CHECK(estimator.size() == 400);
  // π = b: every weight is 1, the estimate is the window's mean reward.
  CHECK(estimator.evaluate(0, behavior.data()) == Approx(mean).epsilon(1e-12));
  // A constant reward is its own average under every policy.
  const std::vector<double> other = random_theta(policy->num_params(), rng, 5.0);
  CHECK(estimator.evaluate(1, other.data()) == Approx(0.25).epsilon(1e-14));
}

namespace {

/// A 1-state environment that fails at its `fail_at`-th step.
class FailingEnvironment final : public Environment {
 public:
  explicit FailingEnvironment(int fail_at) : fail_at_(fail_at) {}
  const EnvShape& shape() const override { return shape_; }
  const std::string& config_text() const override { return kGrid; }
  const double* observation() const override { return &state_; }
  const double* signals() const override { return nullptr; }  // a Python environment has none
  void step(const double*, double* rewards) override {
    if (++steps_ == fail_at_) throw EnvironmentFailure("step failed");
    rewards[0] = rewards[1] = 1.0;
  }

 private:
  EnvShape shape_ = python_env_shape(kGrid);
  int fail_at_, steps_ = 0;
  double state_ = 2.0;
};

}  // namespace

TEST_CASE("python env: a failing step leaves the batch with whole steps only", "[python_env]") {
  const std::unique_ptr<Policy> policy = make_policy("python", kGrid);
  BehaviorActor actor(std::make_unique<FailingEnvironment>(4), *policy, BehaviorSchedule::parse("fixed"), 1);
  TransitionBatch batch;
  actor.begin_batch(batch);
  for (int i = 0; i < 3; ++i) actor.step(batch);
  CHECK_THROWS_AS(actor.step(batch), EnvironmentFailure);
  CHECK(batch.size() == 3);
  CHECK(batch.observations.size() == 3);
  CHECK(batch.actions.size() == 3);
  CHECK(batch.rewards.size() == 6);
  CHECK(actor.next_seq() == 3);
}
