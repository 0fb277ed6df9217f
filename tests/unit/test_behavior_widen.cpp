// The widened behavior (Policy::widen_params, widened_sigma_param, BehaviorActor::widen_behavior):
// draws from the widened copy have spread max(c·σ, floor) (capped by the sigmoid), the density
// sample() returns is that of the widened policy, c = 1 is the identity bit for bit wherever σ
// is at or above the floor, the tabular softmax is unchanged at any spread, and the actor
// publishes the density it drew from.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "chorus/actor.hpp"
#include "chorus/bounded_gaussian.hpp"
#include "chorus/gaussian_policy.hpp"
#include "chorus/linear_gaussian_policy.hpp"
#include "chorus/maze.hpp"
#include "chorus/random.hpp"
#include "chorus/transition.hpp"
#include "policy_test_support.hpp"

using namespace chorus;
using chorus::test::random_theta;

namespace {

constexpr double kHalfLogTwoPi = 0.91893853320467274178;

/// The copy of `theta` widened by `factor` and raised to `floor`.
std::vector<double> widened(const Policy& policy, std::vector<double> theta, double factor, double floor = 0.0) {
  policy.widen_params(theta.data(), BehaviorSpread{factor, floor});
  return theta;
}

/// Draws `n` actions from `theta` at `obs`; checks that each returned log density equals
/// log_prob() and the dense product of normals with the given μ, σ; returns each dimension's
/// sample mean and root mean square deviation from μ.
void check_draws(const Policy& policy, const std::vector<double>& theta, const double* obs, const double* mean,
                 const double* sigma, std::size_t dims, int n, std::vector<double>& mean_out,
                 std::vector<double>& rms_out) {
  Rng rng(77);
  std::vector<double> a(dims), sum(dims, 0.0), sum_sq(dims, 0.0);
  for (int i = 0; i < n; ++i) {
    const double lp = policy.sample(theta.data(), obs, rng, a.data());
    double dense = 0.0;
    for (std::size_t d = 0; d < dims; ++d) {
      const double z = (a[d] - mean[d]) / sigma[d];
      dense += -0.5 * z * z - std::log(sigma[d]) - kHalfLogTwoPi;
      sum[d] += a[d];
      sum_sq[d] += (a[d] - mean[d]) * (a[d] - mean[d]);
    }
    if (i < 200) {
      CHECK(lp == Approx(policy.log_prob(theta.data(), obs, a.data())).epsilon(1e-12));
      CHECK(lp == Approx(dense).epsilon(1e-9));
    }
  }
  mean_out.assign(dims, 0.0);
  rms_out.assign(dims, 0.0);
  for (std::size_t d = 0; d < dims; ++d) {
    mean_out[d] = sum[d] / n;
    rms_out[d] = std::sqrt(sum_sq[d] / n);
  }
}

/// Draws 40 000 actions of a two-dimensional policy from `wide` at `obs` (check_draws) and
/// checks each dimension's sample mean against `mean` and its spread against `expected`, within
/// 4 standard errors; returns the root mean square deviations.
std::vector<double> check_spread(const Policy& policy, const std::vector<double>& wide, const double* obs,
                                 const double* mean, const double* expected) {
  std::vector<double> sample_mean, rms;
  const int n = 40000;
  check_draws(policy, wide, obs, mean, expected, 2, n, sample_mean, rms);
  for (int d = 0; d < 2; ++d) {
    CHECK(std::abs(sample_mean[d] - mean[d]) < 4 * expected[d] / std::sqrt(n));
    CHECK(std::abs(rms[d] / expected[d] - 1.0) < 4 / std::sqrt(2.0 * n));
  }
  return rms;
}

/// A continuous environment for the actor: one fixed observation (a grid cell of the
/// crawler's features), 2 action values, 2 tasks whose rewards are the action's entries.
class PointEnvironment final : public Environment {
 public:
  PointEnvironment() {
    shape_.name = "point";
    shape_.observation_dim = 3;
    shape_.action_dim = 2;
    shape_.reward_names = {"first", "second"};
    shape_.signal_names = {};
  }
  const EnvShape& shape() const override { return shape_; }
  const std::string& config_text() const override { return text_; }
  const double* observation() const override { return obs_; }
  void step(const double* action, double* rewards) override {
    rewards[0] = action[0];
    rewards[1] = action[1];
  }
  const double* signals() const override { return nullptr; }

 private:
  EnvShape shape_;
  std::string text_;
  double obs_[3] = {0.3, 0.6, 1.0};
};

}  // namespace

TEST_CASE("widened_sigma_param: sigma times c, capped by the sigmoid, identity at c = 1", "[widen]") {
  for (double p : {-25.0, -20.0, -6.0, -2.0, 0.0, 1.5, 19.0, 25.0}) {
    INFO("theta_sigma " << p);
    CHECK(widened_sigma_param(p, 1.0) == p);  // bit for bit, even below the floor
    const double sigma = sigmoid(std::max(p, kMinSigmaParam));
    for (double c : {1.5, 2.0, 3.0, 10.0}) {
      INFO("c " << c);
      const double wide = sigmoid(widened_sigma_param(p, c));
      if (c * sigma < sigmoid(kMaxWidenedSigmaParam)) {
        CHECK(wide == Approx(c * sigma).epsilon(1e-12));
      } else {
        CHECK(wide == sigmoid(std::max(p, kMaxWidenedSigmaParam)));  // capped, never narrowed
        CHECK(wide < 1.0);
      }
      CHECK(wide >= sigma);
    }
  }
}

TEST_CASE("widened_sigma_param: a floor raises sigma to it, after c, and leaves a wider sigma alone", "[widen]") {
  for (double p : {-25.0, -6.0, -3.0, -2.0, 0.0, 19.0}) {
    const double sigma = sigmoid(std::max(p, kMinSigmaParam));
    for (double floor : {0.0, 0.05, 0.2, 0.5}) {
      for (double c : {1.0, 2.0}) {
        INFO("theta_sigma " << p << ", floor " << floor << ", c " << c);
        const double wide = sigmoid(std::max(widened_sigma_param(p, c, floor), kMinSigmaParam));  // as at() reads it
        const double expected = std::min(std::max(c * sigma, floor), sigmoid(kMaxWidenedSigmaParam));
        if (c == 1.0 && sigma >= floor) {
          CHECK(widened_sigma_param(p, c, floor) == p);  // at or above the floor: bit for bit
        } else if (expected < sigmoid(kMaxWidenedSigmaParam)) {
          CHECK(wide == Approx(expected).epsilon(1e-12));
        }
        CHECK(wide >= floor);
        CHECK(wide >= sigma);
      }
    }
  }
}

TEST_CASE("crawler Gaussian: a floor widens only the spreads below it", "[widen][gaussian]") {
  const GaussianPolicy policy(FeatureKind::kGrid);
  std::vector<double> theta = random_theta(policy.num_params(), 5, 1.0);
  theta[policy.sigma_param(0)] = -9.0;  // σ0 ≈ 1.2e-4, the collapsed spread
  theta[policy.sigma_param(1)] = -1.0;  // σ1 ≈ 0.269, above the floor
  const double obs[3] = {0.3, 0.6, 1.0};
  double mean[2], sigma[2];
  policy.mean_and_sigma(theta.data(), obs, mean, sigma);
  const std::vector<double> wide = widened(policy, theta, 1.0, 0.05);
  CHECK(wide[policy.sigma_param(1)] == theta[policy.sigma_param(1)]);
  const double expected[2] = {0.05, sigma[1]};
  const std::vector<double> rms = check_spread(policy, wide, obs, mean, expected);
  CHECK(std::abs(rms[0] / sigma[0] - 1.0) > 0.4);  // negative control: not the collapsed σ
}

TEST_CASE("crawler Gaussian: draws of the widened copy have spread c sigma and its density", "[widen][gaussian]") {
  const GaussianPolicy policy(FeatureKind::kGrid);
  std::vector<double> theta = random_theta(policy.num_params(), 5, 1.0);
  theta[policy.sigma_param(0)] = -3.0;  // σ0 ≈ 0.047
  theta[policy.sigma_param(1)] = -1.0;  // σ1 ≈ 0.269: c = 3 reaches 0.81 < the cap
  const double obs[3] = {0.3, 0.6, 1.0};
  double mean[2], sigma[2];
  policy.mean_and_sigma(theta.data(), obs, mean, sigma);

  CHECK(widened(policy, theta, 1.0) == theta);  // c = 1: the identity
  for (double c : {1.5, 3.0}) {
    INFO("c " << c);
    const std::vector<double> wide = widened(policy, theta, c);
    double wide_mean[2], wide_sigma[2];
    policy.mean_and_sigma(wide.data(), obs, wide_mean, wide_sigma);
    for (std::size_t i = 0; i < wide.size(); ++i)
      if (i != policy.sigma_param(0) && i != policy.sigma_param(1)) CHECK(wide[i] == theta[i]);  // μ unchanged
    const double expected[2] = {c * sigma[0], c * sigma[1]};
    std::vector<double> sample_mean, rms;
    const int n = 40000;
    check_draws(policy, wide, obs, mean, expected, 2, n, sample_mean, rms);
    for (int d = 0; d < 2; ++d) {
      CHECK(wide_mean[d] == mean[d]);
      CHECK(wide_sigma[d] == Approx(expected[d]).epsilon(1e-12));
      CHECK(std::abs(sample_mean[d] - mean[d]) < 4 * expected[d] / std::sqrt(n));
      // rms of n normal deviations: relative standard error 1 / sqrt(2 n) ≈ 0.0035
      CHECK(std::abs(rms[d] / expected[d] - 1.0) < 4 / std::sqrt(2.0 * n));
      // negative control: the unwidened σ is far outside that band
      CHECK(std::abs(rms[d] / sigma[d] - 1.0) > 0.4);
    }
  }
}

TEST_CASE("crawler Gaussian: a spread beyond the sigmoid's reach is capped", "[widen][gaussian]") {
  const GaussianPolicy policy(FeatureKind::kBroad);
  std::vector<double> theta(policy.num_params(), 0.0);  // σ = 0.5
  const std::vector<double> wide = widened(policy, theta, 3.0);
  const double obs[3] = {0.5, 0.5, 0.0};
  double mean[2], sigma[2];
  policy.mean_and_sigma(wide.data(), obs, mean, sigma);
  for (int d = 0; d < 2; ++d) CHECK(sigma[d] == sigmoid(kMaxWidenedSigmaParam));
}

TEST_CASE("linear Gaussian: the widened copy scales every dimension's sigma within its box", "[widen][linear_gaussian]") {
  const LinearGaussianPolicy policy(2, 0, ActionBox{{-2.0, 0.0}, {1.0, 0.5}});
  std::vector<double> theta = random_theta(policy.num_params(), 9, 0.5);
  theta[policy.sigma_param(0)] = -2.5;
  theta[policy.sigma_param(1)] = -1.5;
  const double obs[2] = {0.4, -0.7};
  double mean[2], sigma[2];
  policy.mean_and_sigma(theta.data(), obs, mean, sigma);
  CHECK(widened(policy, theta, 1.0) == theta);
  {  // a floor is a share of each dimension's width (3 and 0.5)
    double floor_sigma[2], floor_mean[2];
    const std::vector<double> floored = widened(policy, theta, 1.0, 0.3);
    policy.mean_and_sigma(floored.data(), obs, floor_mean, floor_sigma);
    for (int d = 0; d < 2; ++d) {
      const double width = d == 0 ? 3.0 : 0.5;
      CHECK(floor_mean[d] == mean[d]);
      CHECK(floor_sigma[d] == Approx(std::max(sigma[d], 0.3 * width)).epsilon(1e-12));
    }
  }
  const double c = 2.0;
  const std::vector<double> wide = widened(policy, theta, c);
  const double expected[2] = {c * sigma[0], c * sigma[1]};
  check_spread(policy, wide, obs, mean, expected);
}

TEST_CASE("tabular softmax: widening leaves theta unchanged at any factor", "[widen]") {
  const TabularSoftmaxPolicy policy(5, 4);
  const std::vector<double> theta = random_theta(policy.num_params(), 3, 2.0);
  for (double c : {1.0, 2.0, 10.0}) CHECK(widened(policy, theta, c, 0.3) == theta);
}

TEST_CASE("BehaviorActor: a widened behavior publishes the widened density, and c = 1 is today's stream",
          "[widen][actor]") {
  const GaussianPolicy policy(FeatureKind::kGrid);
  std::vector<std::vector<double>> theta = {random_theta(policy.num_params(), 11, 1.0),
                                            random_theta(policy.num_params(), 12, 1.0)};
  theta[0][policy.sigma_param(0)] = -3.0;
  theta[1][policy.sigma_param(1)] = -4.0;
  auto make = [&](BehaviorSpread spread, bool set_factor) {
    auto actor = std::make_unique<BehaviorActor>(std::make_unique<PointEnvironment>(), policy,
                                                 BehaviorSchedule::parse("switching", 50), 21);
    for (std::size_t k = 0; k < 2; ++k) actor->set_params(k, theta[k].data(), 1);
    if (set_factor) actor->widen_behavior(spread);
    return actor;
  };
  auto run = [](BehaviorActor& actor) {
    TransitionBatch batch;
    actor.begin_batch(batch);
    for (int i = 0; i < 400; ++i) actor.step(batch);
    return batch;
  };
  const TransitionBatch plain = run(*make({}, false));
  const TransitionBatch unit = run(*make({}, true));
  CHECK(unit.actions == plain.actions);
  CHECK(unit.behavior_prob == plain.behavior_prob);

  for (const BehaviorSpread spread : {BehaviorSpread{2.5, 0.0}, BehaviorSpread{1.0, 0.1}}) {
    INFO("factor " << spread.factor << ", floor " << spread.floor);
    auto wide_actor = make(spread, true);
    CHECK(wide_actor->behavior_spread().factor == spread.factor);
    CHECK(wide_actor->behavior_spread().floor == spread.floor);
    const TransitionBatch wide = run(*wide_actor);
    CHECK(wide.actions != plain.actions);
    for (std::size_t i = 0; i < wide.size(); ++i) {
      const std::vector<double> followed = theta[static_cast<std::size_t>(wide.behavior_policy[i])];
      const std::vector<double> widened_theta = widened(policy, followed, spread.factor, spread.floor);
      const double widened_density = std::exp(policy.log_prob(widened_theta.data(), wide.observation(i), wide.action(i)));
      const double target_density = std::exp(policy.log_prob(followed.data(), wide.observation(i), wide.action(i)));
      CHECK(wide.behavior_prob[i] == Approx(widened_density).epsilon(1e-12));
      if (i < 20) CHECK(wide.behavior_prob[i] != Approx(target_density).epsilon(1e-3));  // not the target's
    }
  }
  for (double bad : {0.5, std::nan(""), static_cast<double>(INFINITY)})
    CHECK_THROWS_AS(make({}, false)->widen_behavior({bad, 0.0}), InputError);
  for (double bad : {-0.1, 0.6, std::nan("")})
    CHECK_THROWS_WITH(make({}, false)->widen_behavior({1.0, bad}), Catch::Contains("expected a value in [0, 0.5]"));
}

TEST_CASE("BehaviorActor: an explore share draws that share of the steps from the widened behavior and "
          "publishes the mixture's density",
          "[widen][actor]") {
  const GaussianPolicy policy(FeatureKind::kGrid);
  std::vector<double> theta = random_theta(policy.num_params(), 13, 1.0);
  theta[policy.sigma_param(0)] = -6.0;  // σ ≈ 0.0025, far below the floor
  theta[policy.sigma_param(1)] = -6.0;
  auto run = [&](BehaviorSpread spread) {
    BehaviorActor actor(std::make_unique<PointEnvironment>(), policy, BehaviorSchedule::parse("switching", 50), 31);
    actor.set_params(0, theta.data(), 1);
    actor.set_params(1, theta.data(), 1);
    actor.widen_behavior(spread);
    TransitionBatch batch;
    actor.begin_batch(batch);
    for (int i = 0; i < 4000; ++i) actor.step(batch);
    return batch;
  };
  const std::vector<double> floored = widened(policy, theta, 1.0, 0.1);
  // The share of steps whose action lies more than 8 own σ from the mean in some dimension:
  // a draw from the followed policy almost never does, one from the floor (σ 0.1) does with
  // probability 1 − P(|z| < 0.2)² ≈ 0.975.
  auto far_share = [&](const TransitionBatch& batch) {
    std::size_t far = 0;
    for (std::size_t i = 0; i < batch.size(); ++i) {
      double mean[2], sigma[2];
      policy.mean_and_sigma(theta.data(), batch.observation(i), mean, sigma);
      const double* a = batch.action(i);
      if (std::abs(a[0] - mean[0]) > 8 * sigma[0] || std::abs(a[1] - mean[1]) > 8 * sigma[1]) ++far;
    }
    return static_cast<double>(far) / static_cast<double>(batch.size());
  };
  const double p = 0.25;
  const TransitionBatch mixed = run(BehaviorSpread{1.0, 0.1, p});
  for (std::size_t i = 0; i < mixed.size(); ++i) {
    const double own = std::exp(policy.log_prob(theta.data(), mixed.observation(i), mixed.action(i)));
    const double wide = std::exp(policy.log_prob(floored.data(), mixed.observation(i), mixed.action(i)));
    CHECK(mixed.behavior_prob[i] == Approx((1 - p) * own + p * wide).epsilon(1e-12));
  }
  // binomial: 4000 steps, standard error sqrt(0.24 · 0.76 / 4000) ≈ 0.007; a band of ±0.035
  CHECK(far_share(mixed) == Approx(p * 0.975).margin(0.035));
  CHECK(far_share(run(BehaviorSpread{1.0, 0.1, 1.0})) == Approx(0.975).margin(0.035));  // control: every step floored
  for (double bad : {0.0, -0.2, 1.5, std::nan("")})
    CHECK_THROWS_WITH(run(BehaviorSpread{1.0, 0.1, bad}), Catch::Contains("expected a value in (0, 1]"));
}
