// CrawlerEnvironment on Bullet (crawler.hpp): configuration, physics sanity, hand-written
// gaits, determinism, the registry hooks and the rollout evaluator.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "chorus/crawler.hpp"
#include "chorus/registry.hpp"

using chorus::CrawlerConfig;
using chorus::CrawlerEnvironment;
using chorus::StepEnd;

namespace {

/// Body displacement along x of `steps` agent steps of a hand-written periodic gait: the
/// normalized commands of `gait` in turn, moving on to the next one when a step ends by
/// reaching its command or by the time cap (a step cut short by the touch sensor repeats it).
double run_gait(CrawlerEnvironment& env, const std::vector<std::array<double, 2>>& gait, int steps) {
  const double start = env.pose().body.x;
  double rewards[2];
  double total_reward = 0.0;
  std::size_t phase = 0;
  for (int t = 0; t < steps; ++t) {
    env.step(gait[phase].data(), rewards);
    if (env.last_step_end() != StepEnd::kTouch) phase = (phase + 1) % gait.size();
    REQUIRE(rewards[1] == -rewards[0]);
    total_reward += rewards[0];
  }
  const double displacement = env.pose().body.x - start;
  CHECK(total_reward == Approx(displacement).margin(1e-9));
  return displacement;
}

/// A forward crawl: arm up and folded, swing out, plant the tip far ahead and pull.
const std::vector<std::array<double, 2>> kForwardGait = {{1.0, 1.0}, {0.75, 1.0}, {0.0, 0.25}};

}  // namespace

TEST_CASE("crawler configuration round-trips through YAML and refuses bad values", "[crawler]") {
  CrawlerConfig config;
  config.features = "grid";
  config.body_mass = 1.25;
  config.time_step = 1.0 / 300.0;
  const CrawlerConfig back = CrawlerConfig::parse(config.to_yaml(), "test");
  CHECK(back.features == "grid");
  for (const auto& p : chorus::crawler_parameters()) {
    INFO(p.name);
    CHECK(back.*(p.field) == config.*(p.field));
  }
  CHECK(CrawlerConfig::parse("", "empty").body_length == CrawlerConfig().body_length);
  CHECK_THROWS_AS(CrawlerConfig::parse("body_mas: 1", "typo"), chorus::InputError);
  CHECK_THROWS_AS(CrawlerConfig::parse("body_mass: -1", "negative"), chorus::InputError);
  CHECK_THROWS_AS(CrawlerConfig::parse("body_mass: heavy", "word"), chorus::InputError);
  CHECK_THROWS_AS(CrawlerConfig::parse("features: fine", "features"), chorus::InputError);
  CHECK_THROWS_AS(CrawlerConfig::parse("joint1_min: 1.1\njoint1_max: 1.0", "range"), chorus::InputError);
  CHECK_THROWS_AS(CrawlerConfig::parse("[1, 2]", "list"), chorus::InputError);
  CHECK_THROWS_AS(CrawlerConfig::parse("? [a, b]\n: 1", "complex key"), chorus::InputError);
  CHECK_THROWS_AS(CrawlerConfig::parse("body_mass: [1]", "list value"), chorus::InputError);
}

TEST_CASE("the shipped deploy/envs/crawler.yaml holds the built-in defaults", "[crawler]") {
  chorus::EnvOptions options;
  options.env = "crawler";
  options.crawler_file = std::string(CHORUS_SOURCE_DIR) + "/deploy/envs/crawler.yaml";
  const CrawlerConfig shipped = CrawlerConfig::parse(chorus::load_env_config(options), "shipped");
  const CrawlerConfig defaults;
  for (const auto& p : chorus::crawler_parameters()) {
    INFO(p.name);
    CHECK(shipped.*(p.field) == defaults.*(p.field));
  }
}

TEST_CASE("registry builds the crawler from its options", "[crawler]") {
  chorus::EnvOptions options;
  options.env = "crawler";
  options.features = "grid";
  const std::string text = chorus::load_env_config(options);
  CHECK(CrawlerConfig::parse(text, "text").features == "grid");
  const auto env = chorus::make_environment("crawler", text, 7);
  CHECK(env->shape().name == "crawler");
  CHECK(env->shape().observation_dim == 3);
  CHECK(env->shape().action_dim == 2);
  CHECK_FALSE(env->shape().discrete_actions());
  CHECK(env->shape().reward_names == std::vector<std::string>{"forward", "backward"});
  CHECK(env->config_text() == text);
  const auto policy = chorus::make_policy("crawler", text);
  CHECK(policy->num_params() == 258);
  options.crawler_file = "/nonexistent/crawler.yaml";
  CHECK_THROWS_AS(chorus::load_env_config(options), chorus::InputError);
}

TEST_CASE("the body stays still while the arm holds still", "[crawler][physics]") {
  for (std::uint64_t seed : {1, 2, 3}) {
    CrawlerEnvironment env(CrawlerConfig{}, seed);
    REQUIRE_FALSE(env.touching());  // the start pose clears the ground
    const auto before = env.pose();
    env.hold(5.0);
    const auto after = env.pose();
    INFO("seed " << seed);
    CHECK(std::abs(after.body.x - before.body.x) < 1e-3);
    CHECK(std::abs(after.body.angle) < 1e-3);
    CHECK(after.body.z == Approx(CrawlerConfig{}.body_height / 2).margin(1e-3));
    // Commanding the pose it already has ends the step at once, without motion.
    const double* obs = env.observation();
    const double action[2] = {obs[0], obs[1]};
    double rewards[2];
    env.step(action, rewards);
    CHECK(env.last_step_end() == StepEnd::kReached);
    CHECK(std::abs(rewards[0]) < 1e-4);
  }
}

TEST_CASE("the touch sensor fires when the tip is pressed to the ground, and clears when lifted", "[crawler][physics]") {
  CrawlerEnvironment env(CrawlerConfig{}, 5);
  REQUIRE_FALSE(env.touching());
  double rewards[2];
  const double down[2] = {0.0, 0.5};  // arm down, elbow half bent: the tip is below ground level
  int steps = 0;
  while (!env.touching() && steps < 5) {
    env.step(down, rewards);
    ++steps;
  }
  REQUIRE(env.touching());
  CHECK(env.last_step_end() == StepEnd::kTouch);
  CHECK(env.observation()[2] == 1.0);
  const CrawlerConfig c;
  CHECK(env.pose().tip[1] < c.link_radius + c.touch_distance + 2e-3);
  // Pressing on: the command cannot be reached, the step ends at the time cap, still touching.
  env.step(down, rewards);
  CHECK(env.last_step_end() == StepEnd::kTimeCap);
  CHECK(env.touching());
  const double up[2] = {1.0, 1.0};
  env.step(up, rewards);
  CHECK(env.last_step_end() == StepEnd::kTouch);
  CHECK_FALSE(env.touching());
  CHECK(env.observation()[2] == 0.0);
}

TEST_CASE("observations are normalized joint angles and commands are clipped to the range", "[crawler]") {
  CrawlerEnvironment env(CrawlerConfig{}, 9);
  double rewards[2];
  const double beyond[2] = {7.0, 7.0};  // clipped to (1, 1): arm straight up, in the air
  env.step(beyond, rewards);
  env.step(beyond, rewards);
  CHECK(env.observation()[0] == Approx(1.0).margin(0.03));
  CHECK(env.observation()[1] == Approx(1.0).margin(0.03));
  const auto q = env.joint_angles();
  const CrawlerConfig c;
  CHECK(q[0] == Approx(c.joint1_max).margin(c.reach_tolerance));
  CHECK(q[1] == Approx(c.joint2_max).margin(c.reach_tolerance));
  const double nan_command[2] = {std::nan(""), 0.5};  // a NaN command is read as 0
  env.step(nan_command, rewards);
  CHECK(std::isfinite(rewards[0]));
  for (int i = 0; i < 3; ++i) {
    CHECK(env.observation()[i] >= 0.0);
    CHECK(env.observation()[i] <= 1.0);
  }
}

TEST_CASE("a hand-written periodic gait crawls forward and its mirror crawls backward", "[crawler][physics]") {
  std::vector<std::array<double, 2>> mirror(kForwardGait.rbegin(), kForwardGait.rend());
  for (std::uint64_t seed : {1, 4}) {
    INFO("seed " << seed);
    CrawlerEnvironment forward(CrawlerConfig{}, seed);
    const double ahead = run_gait(forward, kForwardGait, 150);
    CHECK(ahead > 1.5);  // > 7 body lengths in 150 steps
    CrawlerEnvironment backward(CrawlerConfig{}, seed);
    const double behind = run_gait(backward, mirror, 150);
    CHECK(behind < -1.5);
  }
}

TEST_CASE("one seed gives the same trajectory bit for bit", "[crawler][determinism]") {
  const chorus::GaussianPolicy policy(chorus::FeatureKind::kBroad);
  const std::vector<double> theta(policy.num_params(), 0.0);
  const auto run = [&](std::uint64_t seed) {
    CrawlerEnvironment env(CrawlerConfig{}, seed);
    std::ostringstream log;
    env.set_pose_log(&log);
    chorus::Rng rng(seed + 100);
    double action[2], rewards[2];
    std::ostringstream values;
    values.precision(17);
    for (int t = 0; t < 60; ++t) {
      policy.sample(theta.data(), env.observation(), rng, action);
      env.step(action, rewards);
      values << rewards[0] << ' ' << env.observation()[0] << ' ' << env.observation()[1] << ' '
             << env.observation()[2] << '\n';
    }
    return values.str() + log.str();
  };
  const std::string first = run(21);
  CHECK(first == run(21));
  CHECK(first != run(22));
}

TEST_CASE("the pose log has a geometry line, a header and one row per physics step", "[crawler]") {
  CrawlerEnvironment env(CrawlerConfig{}, 2);
  std::ostringstream log;
  env.set_pose_log(&log);
  const std::uint64_t before = env.physics_steps();
  double rewards[2];
  const double action[2] = {0.2, 0.8};
  env.step(action, rewards);
  env.step(action, rewards);
  env.set_pose_log(nullptr);
  env.step(action, rewards);
  std::istringstream in(log.str());
  std::string line;
  std::size_t comments = 0, rows = 0;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.rfind("# crawler ", 0) == 0 || line.rfind("#", 0) == 0) {
      ++comments;
    } else if (line == CrawlerEnvironment::pose_csv_header()) {
      header = true;
    } else {
      ++rows;
      CHECK(std::count(line.begin(), line.end(), ',') == 15);
    }
  }
  CHECK(comments == 2);
  CHECK(header);
  CHECK(rows == env.physics_steps() - before - env.last_physics_steps());
}

TEST_CASE("the rollout evaluator reports avg_reward, seeded and reproducible", "[crawler][evaluator]") {
  chorus::EnvOptions options;
  options.env = "crawler";
  const std::string text = chorus::load_env_config(options);
  const auto policy = chorus::make_policy("crawler", text);
  chorus::EvalOptions eval;
  eval.rollout_steps = 40;
  eval.seed = 3;
  const auto evaluator = chorus::make_evaluator("crawler", text, *policy, eval);
  CHECK(evaluator->metric() == "avg_reward");
  const std::vector<double> theta = policy->initial_params();
  const double forward = evaluator->evaluate(0, theta.data());
  const double backward = evaluator->evaluate(1, theta.data());
  CHECK(std::isfinite(forward));
  CHECK(backward == -forward);  // one rollout, two channels
  CHECK(evaluator->evaluate(0, theta.data()) == forward);
  // The rollout helper agrees with the channel means and reports distance.
  const auto result = chorus::crawler_rollout(CrawlerConfig::parse(text, "t"), *policy, theta.data(), 40, 5, 6);
  CHECK(result.mean_reward.size() == 2);
  CHECK(result.distance == Approx(result.mean_reward[0] * 40).margin(1e-9));
  CHECK(result.sim_time > 0.0);
  CHECK_THROWS_AS(chorus::record_crawler_rollout(text, *policy, theta.data(), 5, 1, "/nonexistent/dir/poses.csv"),
                  chorus::InputError);
}
