// LinearGaussianPolicy (linear_gaussian_policy.hpp), the policy of a Python environment with
// Box actions: densities against a dense reference, eligibilities against finite differences of
// ln π (Box and Discrete observations, σ below its floor), θ = 0 gives N(centre, (width/2)²),
// draws, critic features, the parameter support, clipping, refused shapes, and the Python
// description's Box action space (python_env.hpp) with the WIS estimate over densities.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "chorus/linear_gaussian_policy.hpp"
#include "chorus/python_env.hpp"
#include "chorus/random.hpp"
#include "policy_test_support.hpp"

using chorus::ActionBox;
using chorus::LinearGaussianPolicy;
using chorus::Rng;
using chorus::SparseGradient;
using chorus::test::dense;
using chorus::test::numeric_eligibility;
using chorus::test::random_theta;

namespace {

const double kPi = 3.14159265358979323846;

/// Two action dimensions with different boxes: [-2, 1] and [0, 0.5].
ActionBox two_dims() { return ActionBox{{-2.0, 0.0}, {1.0, 0.5}}; }

/// Dense reference: ln Π_i N(a_i; μ_i, σ_i²), μ_i = low_i + w_i / (1 + e^{−θ_i · x}),
/// σ_i = w_i / (1 + e^{−θ_σi}), x = (obs, 1) (num_states 0) or the one-hot state.
double reference_log_density(const std::vector<double>& theta, const std::vector<double>& obs, std::size_t num_states,
                         const ActionBox& box, const std::vector<double>& action) {
  const std::size_t m = box.dim();
  const std::size_t k_count = num_states > 0 ? num_states : obs.size() + 1;
  std::vector<double> x(k_count, 0.0);
  if (num_states > 0) {
    x[static_cast<std::size_t>(obs[0])] = 1.0;
  } else {
    for (std::size_t k = 0; k < obs.size(); ++k) x[k] = obs[k];
    x[obs.size()] = 1.0;
  }
  double log_density = 0.0;
  for (std::size_t i = 0; i < m; ++i) {
    double z = 0.0;
    for (std::size_t k = 0; k < k_count; ++k) z += theta[i * k_count + k] * x[k];
    const double w = box.high[i] - box.low[i];
    const double mu = box.low[i] + w / (1.0 + std::exp(-z));
    const double sigma = w / (1.0 + std::exp(-theta[m * k_count + i]));
    const double u = (action[i] - mu) / sigma;
    log_density += -0.5 * u * u - std::log(sigma * std::sqrt(2.0 * kPi));
  }
  return log_density;
}

std::vector<double> random_vector(Rng& rng, std::size_t n, double scale) {
  std::vector<double> v(n);
  for (double& x : v) x = scale * (2.0 * rng.uniform() - 1.0);
  return v;
}

}  // namespace

TEST_CASE("linear gaussian: densities equal the dense product of normals, Box and Discrete observations", "[linear_gaussian]") {
  for (const std::size_t num_states : {std::size_t{0}, std::size_t{5}}) {
    const std::size_t dim = num_states > 0 ? 1 : 3;
    const LinearGaussianPolicy policy(dim, num_states, two_dims());
    CHECK(policy.num_params() == 2 * (num_states > 0 ? 5 : 4) + 2);
    Rng rng(3 + num_states);
    for (int trial = 0; trial < 40; ++trial) {
      const auto theta = random_theta(policy.num_params(), 50 + static_cast<std::uint64_t>(trial), 1.5);
      const std::vector<double> obs =
          num_states > 0 ? std::vector<double>{static_cast<double>(trial % 5)} : random_vector(rng, dim, 2.0);
      const std::vector<double> action{-2.5 + 4.0 * rng.uniform(), -0.2 + 0.9 * rng.uniform()};  // outside the box too
      const double expected = std::exp(reference_log_density(theta, obs, num_states, policy.box(), action));
      INFO("states " << num_states << " trial " << trial);
      CHECK(policy.log_prob(theta.data(), obs.data(), action.data()) == Approx(std::log(expected)).epsilon(1e-12));
      SparseGradient g;
      g.reserve(policy.max_eligibility_nonzeros());
      CHECK(policy.prob_and_eligibility(theta.data(), obs.data(), action.data(), g) == Approx(expected).epsilon(1e-12));
    }
  }
}

TEST_CASE("linear gaussian: the eligibility equals finite differences of ln pi, and sigma's is 0 below its floor", "[linear_gaussian]") {
  for (const std::size_t num_states : {std::size_t{0}, std::size_t{4}}) {
    const std::size_t dim = num_states > 0 ? 1 : 2;
    const LinearGaussianPolicy policy(dim, num_states, two_dims());
    SparseGradient g;
    g.reserve(policy.max_eligibility_nonzeros());
    Rng rng(21);
    for (int trial = 0; trial < 30; ++trial) {
      const auto theta = random_theta(policy.num_params(), 300 + static_cast<std::uint64_t>(trial), 1.0);
      const std::vector<double> obs =
          num_states > 0 ? std::vector<double>{static_cast<double>(trial % 4)} : random_vector(rng, dim, 1.5);
      double action[2];
      const double sampled = policy.sample(theta.data(), obs.data(), rng, action);
      const double log_p = policy.log_prob_and_eligibility(theta.data(), obs.data(), action, g);
      CHECK(log_p == Approx(sampled).epsilon(1e-12));
      REQUIRE(g.count <= policy.max_eligibility_nonzeros());
      const auto analytic = dense(g, policy.num_params());
      const auto numeric = numeric_eligibility(policy, theta, obs.data(), action);
      for (std::size_t k = 0; k < theta.size(); ++k) {
        INFO("states " << num_states << " trial " << trial << " param " << k);
        CHECK(analytic[k] == Approx(numeric[k]).margin(1e-6).epsilon(1e-5));
      }
    }
  }
  const LinearGaussianPolicy policy(1, 0, two_dims());
  std::vector<double> theta(policy.num_params(), 0.0);
  theta[policy.sigma_param(1)] = chorus::kMinSigmaParam - 5.0;  // σ_1 at its floor, 0.5 sigmoid(−20)
  const double obs = 0.3, action[2] = {0.1, 0.25 + 1e-9};
  SparseGradient g;
  g.reserve(policy.max_eligibility_nonzeros());
  const double log_p = policy.log_prob_and_eligibility(theta.data(), &obs, action, g);
  CHECK(std::isfinite(log_p));
  double mean[2], sigma[2];
  policy.mean_and_sigma(theta.data(), &obs, mean, sigma);
  CHECK(sigma[1] == Approx(0.5 / (1.0 + std::exp(20.0))).epsilon(1e-12));
  CHECK(dense(g, policy.num_params())[policy.sigma_param(1)] == 0.0);
}

TEST_CASE("linear gaussian: theta = 0 is N((low + high) / 2, ((high - low) / 2)^2) in every dimension", "[linear_gaussian]") {
  const LinearGaussianPolicy policy(3, 0, two_dims());
  const std::vector<double> theta = policy.initial_params();
  REQUIRE(theta == std::vector<double>(policy.num_params(), 0.0));
  const std::vector<double> obs{0.7, -1.2, 3.0};
  double mean[2], sigma[2];
  policy.mean_and_sigma(theta.data(), obs.data(), mean, sigma);
  CHECK(mean[0] == -0.5);
  CHECK(mean[1] == 0.25);
  CHECK(sigma[0] == 1.5);
  CHECK(sigma[1] == 0.25);
  // At the mean the log density is Σ_i −ln σ_i − ln(2π) / 2.
  CHECK(policy.log_prob(theta.data(), obs.data(), mean) ==
        Approx(-std::log(1.5) - std::log(0.25) - std::log(2.0 * kPi)).epsilon(1e-14));
  // Draws: the sample mean and variance of each dimension within 6 standard errors.
  Rng rng(8);
  const int n = 100000;
  double sum[2] = {0, 0}, squares[2] = {0, 0};
  for (int t = 0; t < n; ++t) {
    double a[2];
    const double log_p = policy.sample(theta.data(), obs.data(), rng, a);
    REQUIRE(log_p == Approx(policy.log_prob(theta.data(), obs.data(), a)).epsilon(1e-12));
    for (int i = 0; i < 2; ++i) {
      sum[i] += a[i];
      squares[i] += (a[i] - mean[i]) * (a[i] - mean[i]);
    }
  }
  for (int i = 0; i < 2; ++i) {
    CHECK(std::abs(sum[i] / n - mean[i]) < 6.0 * sigma[i] / std::sqrt(n));
    // Var of the sample variance of a normal: 2 σ⁴ / n.
    CHECK(std::abs(squares[i] / n - sigma[i] * sigma[i]) < 6.0 * std::sqrt(2.0 / n) * sigma[i] * sigma[i]);
  }
}

TEST_CASE("linear gaussian: critic features, parameter support and clipping", "[linear_gaussian]") {
  const LinearGaussianPolicy box_policy(2, 0, two_dims());
  SparseGradient f;
  f.reserve(box_policy.max_value_features());
  const double obs[2] = {0.25, -3.0};
  box_policy.value_features(obs, f);
  CHECK(dense(f, box_policy.num_value_features()) == std::vector<double>{0.25, -3.0, 1.0});

  const LinearGaussianPolicy state_policy(1, 6, two_dims());
  const double state = 4.0;
  f.reserve(state_policy.max_value_features());
  state_policy.value_features(&state, f);
  CHECK(dense(f, 6) == std::vector<double>{0, 0, 0, 0, 1, 0});
  // The support holds every index the eligibility touches, and only those.
  std::vector<std::uint32_t> support;
  state_policy.param_support(&state, support);
  CHECK(support == std::vector<std::uint32_t>{4, 10, 12, 13});
  SparseGradient g;
  g.reserve(state_policy.max_eligibility_nonzeros());
  const std::vector<double> theta = random_theta(state_policy.num_params(), 4, 1.0);
  const double action[2] = {0.0, 0.1};
  state_policy.log_prob_and_eligibility(theta.data(), &state, action, g);
  std::vector<std::uint32_t> touched(g.index.begin(), g.index.begin() + static_cast<std::ptrdiff_t>(g.count));
  CHECK(touched == std::vector<std::uint32_t>{4, 10, 12, 13});

  const double raw[2] = {-7.0, 0.3};
  double clipped[2];
  two_dims().clip(raw, clipped);
  CHECK(clipped[0] == -2.0);
  CHECK(clipped[1] == 0.3);
}

TEST_CASE("linear gaussian: bad shapes and bounds are refused with the value", "[linear_gaussian]") {
  const double inf = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(LinearGaussianPolicy(0, 0, two_dims()), Catch::Contains("observation of 0 values"));
  CHECK_THROWS_WITH(LinearGaussianPolicy(2, 5, two_dims()), Catch::Contains("with 5 states"));
  CHECK_THROWS_WITH(LinearGaussianPolicy(2, 0, ActionBox{}), Catch::Contains("expected 1 to 16 values"));
  CHECK_THROWS_WITH(LinearGaussianPolicy(2, 0, ActionBox{std::vector<double>(17, 0.0), std::vector<double>(17, 1.0)}),
                    Catch::Contains("expected 1 to 16 values"));
  CHECK_THROWS_WITH(LinearGaussianPolicy(2, 0, ActionBox{{0.0, 0.0}, {1.0}}), Catch::Contains("as many in both"));
  CHECK_THROWS_WITH(LinearGaussianPolicy(2, 0, ActionBox{{0.0, -inf}, {1.0, 1.0}}),
                    Catch::Contains("dimension 1") && Catch::Contains("finite bounds with low < high"));
  CHECK_THROWS_WITH(LinearGaussianPolicy(2, 0, ActionBox{{1.0}, {1.0}}), Catch::Contains("low < high"));
}

namespace {

const std::string kPush = R"({"name": "Push", "observation": {"box": [2]},
                              "action": {"box": [2], "low": [-2.0, 0.0], "high": [1.0, 0.5]}, "tasks": ["a", "b"]})";

}  // namespace

TEST_CASE("python env: a Box action space gives the linear-Gaussian policy, and bad bounds are refused", "[linear_gaussian]") {
  const chorus::EnvShape shape = chorus::python_env_shape(kPush);
  CHECK(shape.action_dim == 2);
  CHECK(!shape.discrete_actions());
  CHECK(shape.observation_dim == 2);
  const ActionBox box = chorus::python_action_box(kPush);
  CHECK(box.low == two_dims().low);
  CHECK(box.high == two_dims().high);
  const auto policy = chorus::make_policy("python", kPush);
  REQUIRE(dynamic_cast<const LinearGaussianPolicy*>(policy.get()) != nullptr);
  CHECK(policy->num_params() == 2 * (2 + 1) + 2);
  const std::string discrete_obs = R"({"observation": {"discrete": 7}, "action": {"box": [1], "low": [0], "high": [3]},
                                       "tasks": ["a"]})";
  CHECK(chorus::make_policy("python", discrete_obs)->num_params() == 7 + 1);
  CHECK(chorus::python_action_box(R"({"observation": {"discrete": 2}, "action": {"discrete": 2}, "tasks": ["a"]})")
            .dim() == 0);
  const auto refused = [](const std::string& action) {
    return R"({"observation": {"box": [3]}, "action": )" + action + R"(, "tasks": ["a"]})";
  };
  CHECK_THROWS_WITH(chorus::python_env_shape(refused(R"({"box": [2]})")),
                    Catch::Contains("action_space Box of shape [2] has low missing") && Catch::Contains("finite bounds"));
  CHECK_THROWS_WITH(chorus::python_env_shape(refused(R"({"box": [2], "low": [0, 0], "high": [1]})")),
                    Catch::Contains("has high [1]"));
  CHECK_THROWS_WITH(chorus::python_env_shape(refused(R"({"box": [2], "low": [0, 1], "high": [1, 1]})")),
                    Catch::Contains("dimension 1 are low 1.000000, high 1.000000"));
  CHECK_THROWS_WITH(chorus::python_env_shape(refused(R"({"box": [17], "low": [], "high": []})")),
                    Catch::Contains("action_space Box of shape [17]: expected a flat vector, shape (M,) with M in [1, 16]"));
  CHECK_THROWS_WITH(chorus::python_env_shape(refused(R"({"box": [2, 2], "low": [], "high": []})")),
                    Catch::Contains("shape (M,)"));
}

TEST_CASE("python env: the WIS estimate over Box actions weighs by density ratios", "[linear_gaussian]") {
  const auto policy = chorus::make_policy("python", kPush);
  const auto& gaussian = dynamic_cast<const LinearGaussianPolicy&>(*policy);
  chorus::WisEstimator estimator(*policy, chorus::python_env_shape(kPush), 300);
  Rng rng(12);
  const std::vector<double> behavior = random_theta(policy->num_params(), 9, 0.7);
  struct Step {
    std::vector<double> obs, action;
    double b;
    double rewards[2];
  };
  std::vector<Step> steps(300);
  double mean = 0.0;
  for (Step& s : steps) {
    s.obs = random_vector(rng, 2, 1.0);
    s.action.resize(2);
    s.b = std::exp(gaussian.sample(behavior.data(), s.obs.data(), rng, s.action.data()));
    s.rewards[0] = rng.uniform();
    s.rewards[1] = 0.25;
    estimator.observe(s.obs.data(), s.action.data(), s.b, s.rewards);
    mean += s.rewards[0] / 300.0;
  }
  CHECK(estimator.evaluate(0, behavior.data()) == Approx(mean).epsilon(1e-12));  // π = b: the window's mean
  CHECK(estimator.evaluate(1, random_theta(policy->num_params(), 10, 3.0).data()) == Approx(0.25).epsilon(1e-14));
  for (const double scale : {0.5, 2.0, 4.0}) {  // 4: density ratios far beyond exp's range unless scaled
    const std::vector<double> theta = random_theta(policy->num_params(), 20 + static_cast<std::uint64_t>(scale), scale);
    double weighted = 0.0, total = 0.0, top = -std::numeric_limits<double>::infinity();
    std::vector<double> log_rho;
    for (const Step& s : steps) {
      log_rho.push_back(reference_log_density(theta, s.obs, 0, two_dims(), s.action) - std::log(s.b));
      top = std::max(top, log_rho.back());
    }
    for (std::size_t i = 0; i < steps.size(); ++i) {
      weighted += std::exp(log_rho[i] - top) * steps[i].rewards[0];
      total += std::exp(log_rho[i] - top);
    }
    INFO("scale " << scale);
    CHECK(estimator.evaluate(0, theta.data()) == Approx(weighted / total).epsilon(1e-9));
  }
}
