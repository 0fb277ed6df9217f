// The expected policy gradient's parts (--estimator expected): the policies' action features,
// their expectation under π against sampled means, and the all-action gradient against finite
// differences of Σ c_n E_π[ψ_n]; the action-value critic's update against a dense reference.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include "policy_test_support.hpp"
#include "stream_test_support.hpp"
#include "chorus/bounded_gaussian.hpp"
#include "chorus/checkpoint.hpp"
#include "chorus/critic.hpp"
#include "chorus/environment.hpp"
#include "chorus/learner.hpp"
#include "chorus/linear_policy.hpp"
#include "chorus/policy.hpp"
#ifdef CHORUS_TEST_GAUSSIAN
#include "chorus/gaussian_policy.hpp"
#endif

using chorus::Policy;
using chorus::Rng;
using chorus::SparseGradient;
using chorus::test::dense;
using chorus::test::random_theta;
using chorus::test::with_sigma_lift;

namespace {

/// J(θ) = Σ_n c_n E_{a∼π(·|obs; θ)}[ψ_n(a)] as the policy computes it.
double expected_objective(const Policy& policy, const std::vector<double>& theta, const double* obs,
                          const std::vector<double>& coeffs) {
  std::vector<double> expected(coeffs.size());
  policy.expected_action_features(theta.data(), obs, expected.data());
  double j = 0.0;
  for (std::size_t n = 0; n < coeffs.size(); ++n) j += coeffs[n] * expected[n];
  return j;
}

/// expected_gradient() against central differences of J, h = 1e-6, every parameter.
void check_gradient(const Policy& policy, std::vector<double> theta, const double* obs,
                    const std::vector<double>& coeffs) {
  SparseGradient g;
  g.reserve(policy.max_eligibility_nonzeros());
  policy.expected_gradient(theta.data(), obs, coeffs.data(), g);
  const std::vector<double> analytic = dense(g, theta.size());
  const double h = 1e-6;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    const double keep = theta[i];
    theta[i] = keep + h;
    const double up = expected_objective(policy, theta, obs, coeffs);
    theta[i] = keep - h;
    const double down = expected_objective(policy, theta, obs, coeffs);
    theta[i] = keep;
    INFO("parameter " << i);
    CHECK(analytic[i] == Approx((up - down) / (2 * h)).margin(1e-7));
  }
}

/// E_π[ψ] against the mean of ψ over `draws` samples: within 5 standard errors per feature.
void check_expectation(const Policy& policy, const std::vector<double>& theta, const double* obs, int draws) {
  const std::size_t m = policy.num_action_features();
  std::vector<double> expected(m), psi(m), sum(m, 0.0), sum_sq(m, 0.0);
  policy.expected_action_features(theta.data(), obs, expected.data());
  Rng rng(11);
  std::vector<double> action(4);
  for (int d = 0; d < draws; ++d) {
    policy.sample(theta.data(), obs, rng, action.data());
    policy.action_features(action.data(), psi.data());
    for (std::size_t n = 0; n < m; ++n) {
      sum[n] += psi[n];
      sum_sq[n] += psi[n] * psi[n];
    }
  }
  for (std::size_t n = 0; n < m; ++n) {
    const double mean = sum[n] / draws;
    const double se = std::sqrt(std::max(sum_sq[n] / draws - mean * mean, 0.0) / draws);
    INFO("feature " << n << ": sampled " << mean << " ± " << se << ", expected " << expected[n]);
    CHECK(std::fabs(mean - expected[n]) <= 5.0 * se + 1e-12);
  }
}

}  // namespace

TEST_CASE("tabular softmax: one-hot action features, their expectation and the all-action gradient", "[expected]") {
  const chorus::TabularSoftmaxPolicy policy(5, 4);
  const std::vector<double> theta = random_theta(policy.num_params(), 3, 1.0);
  const double obs[1] = {2.0};
  std::vector<double> psi(4);
  const double action[1] = {3.0};
  policy.action_features(action, psi.data());
  CHECK(psi == std::vector<double>{0.0, 0.0, 0.0, 1.0});
  check_expectation(policy, theta, obs, 200000);
  check_gradient(policy, theta, obs, {0.3, -1.2, 0.7, 2.0});
  SparseGradient g;
  g.reserve(policy.max_eligibility_nonzeros());
  policy.expected_gradient(theta.data(), obs, std::vector<double>(4, 1.5).data(), g);
  for (std::size_t j = 0; j < g.count; ++j) CHECK(g.value[j] == Approx(0.0).margin(1e-15));  // a constant Q: no gradient
}

#ifdef CHORUS_TEST_GAUSSIAN
TEST_CASE("Gaussian policy: RBF action features, their expectation and the all-action gradient", "[expected]") {
  for (const auto kind : {chorus::FeatureKind::kGrid, chorus::FeatureKind::kBroad}) {
    const chorus::GaussianPolicy policy(kind);
    const std::size_t m = policy.num_action_features();
    std::vector<double> theta = random_theta(policy.num_params(), 5, 0.8);
    theta[policy.sigma_param(0)] = -1.0;
    theta[policy.sigma_param(1)] = 0.5;
    const double obs[3] = {0.3, 0.8, 1.0};
    const double action[2] = {0.75, 0.25};
    std::vector<double> psi(m);
    policy.action_features(action, psi.data());
    REQUIRE(m == 65);
    CHECK(psi[0] == 1.0);
    CHECK(psi[1 + 6 * 8 + 1] == Approx(std::exp(-0.5 * (2 * 0.0625 * 0.0625) / (0.125 * 0.125))));  // centres 0.8125, 0.1875
    check_expectation(policy, theta, obs, 400000);
    check_gradient(policy, theta, obs, random_theta(m, 9, 1.0));
  }
}
#endif

TEST_CASE("action-value critic: expected-SARSA update against a dense reference", "[expected][critic]") {
  chorus::CriticOptions options;
  options.step = 0.2;
  options.rate_ratio = 0.5;
  chorus::ActionValueCritic critic(3, 2, options);
  std::vector<double> w(6, 0.0);  // the reference: W row-major (feature, action feature)
  double rate = 0.0;
  SparseGradient x;
  x.reserve(2);
  x.push(0, 1.0);
  x.push(2, 0.5);
  const double psi[2] = {1.0, -0.4};
  for (const double delta : {0.7, -0.2, 1.3}) {
    critic.update(x, psi, 0.5, delta);  // λ = 0: the weight does not enter
    rate += 0.5 * 0.2 * delta;
    for (const std::size_t k : {0u, 2u})
      for (std::size_t n = 0; n < 2; ++n) w[k * 2 + n] += 0.2 * delta * (k == 0 ? 1.0 : 0.5) * psi[n];
  }
  CHECK(critic.reward_rate() == Approx(rate));
  for (std::size_t i = 0; i < 6; ++i) CHECK(critic.state().weights[i] == Approx(w[i]));
  double coeffs[2];
  critic.coefficients(x, coeffs);
  for (std::size_t n = 0; n < 2; ++n) CHECK(coeffs[n] == Approx(w[0 * 2 + n] + 0.5 * w[2 * 2 + n]));

  // With λ: z ← λ min(ρ, 1) z + x ψᵀ, W ← W + β δ z.
  options.lambda = 0.6;
  chorus::ActionValueCritic traced(3, 2, options);
  std::vector<double> w2(6, 0.0), z(6, 0.0);
  const double rhos[3] = {0.4, 2.0, 1.0}, deltas[3] = {0.7, -0.2, 1.3};
  for (int t = 0; t < 3; ++t) {
    traced.update(x, psi, rhos[t], deltas[t]);
    for (std::size_t i = 0; i < 6; ++i) z[i] *= 0.6 * std::min(rhos[t], 1.0);
    for (const std::size_t k : {0u, 2u})
      for (std::size_t n = 0; n < 2; ++n) z[k * 2 + n] += (k == 0 ? 1.0 : 0.5) * psi[n];
    for (std::size_t i = 0; i < 6; ++i) w2[i] += 0.2 * deltas[t] * z[i];
  }
  for (std::size_t i = 0; i < 6; ++i) CHECK(traced.state().weights[i] == Approx(w2[i]));
  for (std::size_t i = 0; i < 6; ++i) CHECK(traced.state().trace[i] == Approx(z[i]));
  traced.reset_trace();
  CHECK(traced.state().trace == std::vector<double>(6, 0.0));
  options.step = 1.5;
  CHECK_THROWS_WITH(chorus::ActionValueCritic(3, 2, options), Catch::Contains("--critic-step"));
}

namespace {

using chorus::Learner;
using chorus::LearnerMode;
using chorus::LearnerOptions;
using chorus::TransitionBatch;

/// The expected-policy-gradient learner written plainly: a dense W, the waiting step as copies
/// of its observation and action, θ stepped entry by entry from a dense gradient.
struct DenseExpected {
  std::size_t obs_dim, action_dim;
  const Policy& policy;
  LearnerOptions o;
  std::size_t task;
  std::size_t m;
  std::vector<double> w, z, theta, v;
  double rbar = 0.0, t = 0.0;
  bool waiting = false, broken = false;
  std::vector<double> wait_obs, wait_action;
  double wait_reward = 0.0, wait_rho = 0.0;

  DenseExpected(const Policy& p, LearnerOptions options, std::size_t task_index, const TransitionBatch& stream)
      : obs_dim(stream.observation_dim), action_dim(stream.action_dim), policy(p), o(options), task(task_index), m(p.num_action_features()),
        w(p.num_value_features() * m, 0.0), z(w.size(), 0.0), theta(p.initial_params()), v(theta.size(), 0.0) {}

  std::vector<double> x_of(const double* obs) const {
    SparseGradient x;
    x.reserve(policy.max_value_features());
    policy.value_features(obs, x);
    return dense(x, policy.num_value_features());
  }
  std::vector<double> coeffs(const std::vector<double>& x) const {
    std::vector<double> c(m, 0.0);
    for (std::size_t k = 0; k < x.size(); ++k)
      for (std::size_t n = 0; n < m; ++n) c[n] += x[k] * w[k * m + n];
    return c;
  }
  void close(const double* next_obs) {
    waiting = false;
    std::vector<double> next_expected(m), psi(m);
    policy.expected_action_features(theta.data(), next_obs, next_expected.data());
    policy.action_features(wait_action.data(), psi.data());
    const std::vector<double> x = x_of(wait_obs.data()), c_next = coeffs(x_of(next_obs)), c = coeffs(x);
    double q_next = 0.0, q = 0.0;
    for (std::size_t n = 0; n < m; ++n) {
      q_next += c_next[n] * next_expected[n];
      q += c[n] * psi[n];
    }
    const double delta = wait_reward - rbar + q_next - q;
    const double decay = o.critic.lambda * std::min(wait_rho, 1.0);  // Retrace: cut where π would not act so
    for (std::size_t k = 0; k < x.size(); ++k)
      for (std::size_t n = 0; n < m; ++n) z[k * m + n] = decay * z[k * m + n] + x[k] * psi[n];
    for (std::size_t i = 0; i < w.size(); ++i) w[i] += o.critic.step * delta * z[i];
    rbar += o.critic.rate_ratio * o.critic.step * delta;
  }
  void actor(const double* obs, double scale) {
    SparseGradient g;
    g.reserve(policy.max_eligibility_nonzeros());
    policy.expected_gradient(theta.data(), obs, coeffs(x_of(obs)).data(), g);
    const std::vector<double> grad = dense(g, theta.size());
    const double alpha = scale * (o.alpha_decay > 0 ? o.alpha / (1.0 + t / o.alpha_decay) : o.alpha);
    for (std::size_t i = 0; i < theta.size(); ++i) {
      const double a = i < policy.state_independent_begin() ? alpha : alpha * o.sigma_alpha_scale;
      if (o.actor_rms == 0.0) {
        theta[i] += a * grad[i];
      } else if (grad[i] != 0.0) {
        v[i] = o.actor_rms * v[i] + (1.0 - o.actor_rms) * grad[i] * grad[i];
        theta[i] += a * grad[i] / (std::sqrt(v[i]) + o.actor_rms_eps);
      }
    }
  }
  void step(const double* obs, const double* action, double behavior_prob, const double* rewards,
            std::int32_t behavior_policy) {
    if (o.sigma_lift_at > 0.0 && t == o.sigma_lift_at) chorus::test::lift_spreads(policy, theta, o.sigma_lift_to);
    if (o.mode == LearnerMode::kOnPolicy && behavior_policy != static_cast<std::int32_t>(task)) {
      if (waiting) close(obs);
      broken = true;
      t += 1.0;
      return;
    }
    if (broken) std::fill(z.begin(), z.end(), 0.0);  // the hand-over resets the traces
    broken = false;
    double rho = std::exp(policy.log_prob(theta.data(), obs, action)) / behavior_prob;
    if (o.truncate > 0.0) rho = std::min(rho, o.truncate);
    if (waiting) close(obs);
    wait_rho = rho;
    const bool scaled = behavior_policy != static_cast<std::int32_t>(task) && t >= o.other_step_from;
    const double scale = scaled ? o.other_step_scale : 1.0;
    if (scale > 0.0) actor(obs, scale);
    wait_obs.assign(obs, obs + obs_dim);
    wait_action.assign(action, action + action_dim);
    wait_reward = rewards[task];
    waiting = true;
    t += 1.0;
  }
};

LearnerOptions expected_options(double alpha, LearnerMode mode, double rms, double decay, double sigma_scale,
                                double lambda = 0.0) {
  LearnerOptions o;
  o.critic.lambda = lambda;
  o.truncate = 1.0;
  o.estimator = chorus::Estimator::kExpected;
  o.alpha = alpha;
  o.mode = mode;
  o.critic.step = 0.2;
  o.critic.rate_ratio = 0.3;
  o.actor_rms = rms;
  o.alpha_decay = decay;
  o.sigma_alpha_scale = sigma_scale;
  return o;
}

/// `o` with the actor's step at another policy's steps scaled by `scale` (--other-step-scale)
/// from stream step `from` on (--other-step-from).
LearnerOptions with_other_step(LearnerOptions o, double scale, double from = 0.0) {
  o.other_step_scale = scale;
  o.other_step_from = from;
  return o;
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::fabs(a[i] - b[i]));
  return d;
}

/// Feeds `stream` to a Learner and to the dense reference and checks θ, W and r̄ agree.
void check_expected_against_dense(const Policy& policy, const LearnerOptions& options, const TransitionBatch& stream) {
  INFO(options.describe());
  Learner learner(policy, 0, stream.num_rewards, options);
  DenseExpected reference(policy, options, 0, stream);
  for (std::size_t i = 0; i < stream.size(); ++i) {
    learner.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                 stream.behavior_policy[i]);
    reference.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                   stream.behavior_policy[i]);
  }
  CHECK(max_difference(learner.theta(), reference.theta) < 1e-9);
  CHECK(max_difference(learner.state().critic.weights, reference.w) < 1e-9);
  CHECK(learner.state().critic.reward_rate == Approx(reference.rbar).margin(1e-12));
  CHECK(learner.theta() != policy.initial_params());
}

}  // namespace

TEST_CASE("Learner's expected estimator equals a dense reference on the maze, off- and on-policy", "[expected]") {
  const std::string text = chorus::load_env_config({});
  const auto policy = chorus::make_policy("maze", text);
  const TransitionBatch stream = chorus::test::maze_stream(3000, 71, "switching");
  for (const LearnerOptions& options :
       {expected_options(0.5, LearnerMode::kOffPolicy, 0.0, 0.0, 1.0), expected_options(0.5, LearnerMode::kOnPolicy, 0.0, 0.0, 1.0),
        expected_options(0.02, LearnerMode::kOffPolicy, 0.99, 500.0, 1.0),
        expected_options(0.02, LearnerMode::kOnPolicy, 0.99, 0.0, 1.0),
        expected_options(0.5, LearnerMode::kOffPolicy, 0.0, 0.0, 1.0, 0.8),
        expected_options(0.02, LearnerMode::kOnPolicy, 0.99, 0.0, 1.0, 0.6),
        with_other_step(expected_options(0.02, LearnerMode::kOffPolicy, 0.99, 0.0, 1.0, 0.6), 0.0),
        with_other_step(expected_options(0.5, LearnerMode::kOffPolicy, 0.0, 0.0, 1.0, 0.0), 0.3),
        with_other_step(expected_options(0.02, LearnerMode::kOffPolicy, 0.99, 0.0, 1.0, 0.6), 0.0, 1200.0)})
    check_expected_against_dense(*policy, options, stream);
}

#ifdef CHORUS_TEST_GAUSSIAN
namespace {
/// 1500 steps: random crawler observations, actions of two fixed behaviors taking turns every 50
/// steps (behavior_policy 0 and 1), rewards a_0 − 1/2 and 1/2 − a_0.
TransitionBatch gaussian_stream(const Policy& policy) {
  Rng rng(17);
  const std::vector<std::vector<double>> behaviors = {random_theta(policy.num_params(), 21, 0.5),
                                                      random_theta(policy.num_params(), 22, 0.5)};
  TransitionBatch stream;
  stream.observation_dim = 3;
  stream.action_dim = 2;
  stream.num_rewards = 2;
  stream.clear(0);
  for (int t = 0; t < 1500; ++t) {
    const double obs[3] = {rng.uniform(), rng.uniform(), rng.uniform() < 0.5 ? 0.0 : 1.0};
    const int who = (t / 50) % 2;
    double action[2];
    const double log_p = policy.sample(behaviors[who].data(), obs, rng, action);
    stream.observations.insert(stream.observations.end(), obs, obs + 3);
    stream.actions.insert(stream.actions.end(), action, action + 2);
    stream.behavior_prob.push_back(std::exp(log_p));
    stream.behavior_policy.push_back(who);
    stream.param_version.push_back(0);
    stream.rewards.push_back(action[0] - 0.5);
    stream.rewards.push_back(0.5 - action[0]);
  }
  return stream;
}
}  // namespace

TEST_CASE("Learner's expected estimator equals a dense reference on the Gaussian policy", "[expected][gaussian]") {
  for (const auto kind : {chorus::FeatureKind::kGrid, chorus::FeatureKind::kBroad}) {
    INFO(chorus::to_string(kind));
    const chorus::GaussianPolicy policy(kind);
    const TransitionBatch stream = gaussian_stream(policy);
    for (const LearnerOptions& options :
         {expected_options(0.2, LearnerMode::kOffPolicy, 0.0, 0.0, 1.0), expected_options(0.2, LearnerMode::kOnPolicy, 0.0, 0.0, 0.3),
          expected_options(0.01, LearnerMode::kOffPolicy, 0.99, 300.0, 0.2),
          expected_options(0.01, LearnerMode::kOnPolicy, 0.99, 0.0, 1.0),
          expected_options(0.05, LearnerMode::kOffPolicy, 0.0, 0.0, 1.0, 0.8),
          expected_options(0.01, LearnerMode::kOffPolicy, 0.99, 300.0, 0.2, 0.5),
          with_other_step(expected_options(0.01, LearnerMode::kOffPolicy, 0.99, 0.0, 0.2, 0.8), 0.0),
          with_other_step(expected_options(0.01, LearnerMode::kOffPolicy, 0.99, 0.0, 0.2, 0.8), 0.0, 700.0),
          with_sigma_lift(expected_options(0.01, LearnerMode::kOffPolicy, 0.99, 0.0, 1.0, 0.5), 700.0, 0.3),
          with_sigma_lift(expected_options(0.01, LearnerMode::kOnPolicy, 0.99, 0.0, 1.0, 0.5), 700.0, 0.3)})
      check_expected_against_dense(policy, options, stream);
  }
}

TEST_CASE("The sigma lift (sigma_lift_at) raises the spreads below sigma_lift_to once, at its stream step", "[expected][gaussian]") {
  const chorus::GaussianPolicy policy(chorus::FeatureKind::kGrid);
  const TransitionBatch stream = gaussian_stream(policy);
  const LearnerOptions plain = expected_options(0.01, LearnerMode::kOffPolicy, 0.99, 0.0, 1.0, 0.5);
  Learner without(policy, 0, stream.num_rewards, plain);
  Learner lifted(policy, 0, stream.num_rewards, with_sigma_lift(plain, 700.0, 0.3));
  const auto sigmas = [&](const Learner& learner) {
    const std::vector<double>& theta = learner.theta();
    std::vector<double> out;
    for (std::size_t i = policy.state_independent_begin(); i < theta.size(); ++i) out.push_back(chorus::sigmoid(theta[i]));
    return out;
  };
  for (std::size_t i = 0; i <= 700; ++i)
    for (Learner* learner : {&without, &lifted})
      learner->step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                    stream.behavior_policy[i]);
  for (double sigma : sigmas(without)) REQUIRE(sigma < 0.25);  // collapsed below the lift: it must act
  for (double sigma : sigmas(lifted)) CHECK(sigma == Approx(0.3).margin(0.02));  // lifted, then one actor step
}
#endif

TEST_CASE("Learner's expected estimator resumes from a checkpoint bit for bit, and needs action features", "[expected][checkpoint]") {
  const std::string text = chorus::load_env_config({});
  const auto policy = chorus::make_policy("maze", text);
  const TransitionBatch stream = chorus::test::maze_stream(2000, 73, "switching");
  const LearnerOptions options = expected_options(0.02, LearnerMode::kOffPolicy, 0.99, 0.0, 1.0, 0.7);
  Learner whole(*policy, 1, 4, options), first(*policy, 1, 4, options);
  auto feed = [&](Learner& l, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i)
      l.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i), stream.behavior_policy[i]);
  };
  feed(whole, 0, 2000);
  feed(first, 0, 777);
  const std::string path = (std::filesystem::temp_directory_path() / "chorus-expected-checkpoint.test").string();
  chorus::save_checkpoint(path, {"goal1", options.describe(), 3, first.state()});
  const chorus::LearnerCheckpoint loaded = chorus::load_checkpoint(path);
  std::filesystem::remove(path);
  REQUIRE(loaded.state.have_pending);
  Learner resumed(*policy, 1, 4, options);
  resumed.restore(loaded.state);
  feed(resumed, 777, 2000);
  CHECK(resumed.theta() == whole.theta());
  CHECK(resumed.state().critic.weights == whole.state().critic.weights);
  CHECK(resumed.state().critic.reward_rate == whole.state().critic.reward_rate);
  CHECK(resumed.state().critic.trace == whole.state().critic.trace);
  CHECK(!whole.state().critic.trace.empty());

  // The state critic's learner refuses this state (its waiting step has action features).
  LearnerOptions critic = options;
  critic.estimator = chorus::Estimator::kCritic;
  Learner other(*policy, 1, 4, critic);
  CHECK_THROWS_AS(other.restore(loaded.state), chorus::InputError);
  // A policy without action features is refused, naming the estimator.
  const chorus::LinearSoftmaxPolicy linear(3, 2);
  CHECK_THROWS_WITH(Learner(linear, 0, 1, options), Catch::Contains("--estimator expected"));
}
