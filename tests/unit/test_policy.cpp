// TabularSoftmaxPolicy (policy.hpp): probabilities, eligibility, sampling, numerical range.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "policy_test_support.hpp"
#include "chorus/demand.hpp"
#include "chorus/policy.hpp"
#include "chorus/random.hpp"

using chorus::Rng;
using chorus::SparseGradient;
using chorus::TabularSoftmaxPolicy;
using chorus::InvariantError;

using chorus::test::dense;
using chorus::test::random_theta;

namespace {

/// Softmax of row `s`, computed here in long double.
std::vector<double> reference_probs(const std::vector<double>& theta, std::size_t s, std::size_t A) {
  long double mx = theta[s * A];
  for (std::size_t a = 1; a < A; ++a) mx = std::max<long double>(mx, theta[s * A + a]);
  long double z = 0;
  for (std::size_t a = 0; a < A; ++a) z += std::exp(static_cast<long double>(theta[s * A + a]) - mx);
  std::vector<double> p(A);
  for (std::size_t a = 0; a < A; ++a)
    p[a] = static_cast<double>(std::exp(static_cast<long double>(theta[s * A + a]) - mx) / z);
  return p;
}

struct Fixture {
  static constexpr std::size_t S = 5, A = 4;
  TabularSoftmaxPolicy policy{S, A};
  SparseGradient grad;
  Fixture() { grad.reserve(policy.max_eligibility_nonzeros()); }
};

}  // namespace

TEST_CASE("TabularSoftmaxPolicy: shape and initial parameters", "[policy]") {
  TabularSoftmaxPolicy policy(24, 4);
  CHECK(policy.num_params() == 96);
  CHECK(policy.num_states() == 24);
  CHECK(policy.num_actions() == 4);
  CHECK(policy.max_eligibility_nonzeros() >= 4);
  const auto init = policy.initial_params();
  REQUIRE(init.size() == 96);
  for (double t : init) CHECK(t == 0.0);
  double probs[4];
  policy.probabilities(init.data(), 7, probs);
  for (double p : probs) CHECK(p == Approx(0.25).margin(1e-15));
}

TEST_CASE_METHOD(Fixture, "TabularSoftmaxPolicy: probabilities are the softmax and sum to 1", "[policy]") {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const auto theta = random_theta(policy.num_params(), seed, 3.0);
    for (std::size_t s = 0; s < S; ++s) {
      double probs[A];
      policy.probabilities(theta.data(), s, probs);
      const auto ref = reference_probs(theta, s, A);
      double sum = 0.0;
      for (std::size_t a = 0; a < A; ++a) {
        CHECK(probs[a] > 0.0);
        CHECK(probs[a] == Approx(ref[a]).epsilon(1e-13));
        sum += probs[a];
      }
      CHECK(sum == Approx(1.0).epsilon(1e-14));
    }
  }
}

TEST_CASE_METHOD(Fixture, "TabularSoftmaxPolicy: eligibility equals central differences of ln pi", "[policy]") {
  // Every (state, action), every component of θ (including other states' rows, which must be
  // zero). The correct formula is 1 - P(a_i|s) for k = i and -P(a_k|s) for k != i (the paper's
  // -P(a_i|s) is a typo); the finite differences decide, independently of either formula.
  const double h = 1e-5;
  // Central-difference error: h^2/6 |f'''| <= h^2 (softmax log-derivatives are bounded by 1) and
  // rounding ~ eps |ln pi| / h; both far below the tolerance.
  const double tol = 1e-8;
  for (std::uint64_t seed = 100; seed < 105; ++seed) {
    auto theta = random_theta(policy.num_params(), seed, 2.0);
    for (std::size_t s = 0; s < S; ++s) {
      double probs[A];
      policy.probabilities(theta.data(), s, probs);
      for (std::size_t i = 0; i < A; ++i) {
        const double obs = static_cast<double>(s), act = static_cast<double>(i);
        policy.log_prob_and_eligibility(theta.data(), &obs, &act, grad);
        REQUIRE(grad.count <= policy.max_eligibility_nonzeros());
        const auto e = dense(grad, policy.num_params());
        for (std::size_t k = 0; k < policy.num_params(); ++k) {
          const double saved = theta[k];
          theta[k] = saved + h;
          const double up = policy.log_prob(theta.data(), &obs, &act);
          theta[k] = saved - h;
          const double down = policy.log_prob(theta.data(), &obs, &act);
          theta[k] = saved;
          const double fd = (up - down) / (2 * h);
          INFO("seed " << seed << " state " << s << " action " << i << " param " << k);
          CHECK(std::abs(e[k] - fd) < tol);
          // And the closed form, to rounding.
          const bool in_row = k / A == s;
          const double closed = in_row ? ((k % A == i ? 1.0 : 0.0) - probs[k % A]) : 0.0;
          CHECK(e[k] == Approx(closed).margin(1e-14));
        }
      }
    }
  }
}

TEST_CASE_METHOD(Fixture, "TabularSoftmaxPolicy: eligibility is overwritten, not accumulated", "[policy]") {
  const auto theta = random_theta(policy.num_params(), 3, 1.0);
  const double obs = 2.0, act = 1.0, act2 = 3.0;
  policy.log_prob_and_eligibility(theta.data(), &obs, &act2, grad);
  policy.log_prob_and_eligibility(theta.data(), &obs, &act, grad);
  const auto e1 = dense(grad, policy.num_params());
  SparseGradient fresh;
  fresh.reserve(policy.max_eligibility_nonzeros());
  policy.log_prob_and_eligibility(theta.data(), &obs, &act, fresh);
  CHECK(e1 == dense(fresh, policy.num_params()));
}

TEST_CASE_METHOD(Fixture, "TabularSoftmaxPolicy: log_prob agrees with log_prob_and_eligibility and probabilities",
                 "[policy]") {
  const auto theta = random_theta(policy.num_params(), 8, 4.0);
  for (std::size_t s = 0; s < S; ++s) {
    double probs[A];
    policy.probabilities(theta.data(), s, probs);
    for (std::size_t a = 0; a < A; ++a) {
      const double obs = static_cast<double>(s), act = static_cast<double>(a);
      const double lp = policy.log_prob(theta.data(), &obs, &act);
      const double lp2 = policy.log_prob_and_eligibility(theta.data(), &obs, &act, grad);
      CHECK(lp == Approx(lp2).margin(1e-14));
      CHECK(lp == Approx(std::log(probs[a])).margin(1e-13));
    }
  }
}

TEST_CASE_METHOD(Fixture, "TabularSoftmaxPolicy: prob_and_eligibility is the probability with the same eligibility",
                 "[policy]") {
  const auto theta = random_theta(policy.num_params(), 9, 6.0);
  const chorus::Policy& generic = policy;  // the virtual call, as other callers make it
  SparseGradient from_log;
  from_log.reserve(policy.max_eligibility_nonzeros());
  for (std::size_t s = 0; s < S; ++s) {
    const auto expected = reference_probs(theta, s, A);
    for (std::size_t a = 0; a < A; ++a) {
      const double obs = static_cast<double>(s), act = static_cast<double>(a);
      const double lp = policy.log_prob_and_eligibility(theta.data(), &obs, &act, from_log);
      const double p = generic.prob_and_eligibility(theta.data(), &obs, &act, grad);
      CHECK(p == Approx(expected[a]).epsilon(1e-14));
      CHECK(p == Approx(std::exp(lp)).epsilon(1e-14));
      CHECK(dense(grad, policy.num_params()) == dense(from_log, policy.num_params()));  // bit for bit
    }
  }
}

TEST_CASE_METHOD(Fixture, "TabularSoftmaxPolicy: an index outside the table is an invariant error in every build",
                 "[policy]") {
  const auto theta = random_theta(policy.num_params(), 3, 1.0);
  const double good_obs = 1.0, good_act = 2.0, bad_obs = static_cast<double>(S), bad_act = static_cast<double>(A);
  CHECK_NOTHROW(policy.prob_and_eligibility(theta.data(), &good_obs, &good_act, grad));
  CHECK_THROWS_AS(policy.prob_and_eligibility(theta.data(), &good_obs, &bad_act, grad), InvariantError);
  CHECK_THROWS_AS(policy.prob_and_eligibility(theta.data(), &bad_obs, &good_act, grad), InvariantError);
  CHECK_THROWS_AS(policy.log_prob(theta.data(), &good_obs, &bad_act), InvariantError);
  CHECK_THROWS_AS(policy.log_prob_and_eligibility(theta.data(), &good_obs, &bad_act, grad), InvariantError);
}

TEST_CASE("TabularSoftmaxPolicy: more actions than its stack buffers hold are refused at construction",
          "[policy]") {
  CHECK_NOTHROW(TabularSoftmaxPolicy(3, 64));
  CHECK_THROWS_WITH(TabularSoftmaxPolicy(3, 65), Catch::Contains("at most 64 actions, not 65"));
}

TEST_CASE_METHOD(Fixture, "TabularSoftmaxPolicy: sample frequencies match the probabilities", "[policy]") {
  // Row 3 gets the probabilities (0.1, 0.2, 0.3, 0.4) exactly: θ = ln p.
  std::vector<double> theta = random_theta(policy.num_params(), 5, 1.0);
  const double target[A] = {0.1, 0.2, 0.3, 0.4};
  for (std::size_t a = 0; a < A; ++a) theta[3 * A + a] = std::log(target[a]);
  Rng rng(2718);
  const int n = 200000;
  std::vector<int> count(A, 0);
  const double obs = 3.0;
  for (int i = 0; i < n; ++i) {
    double action = -1.0;
    const double lp = policy.sample(theta.data(), &obs, rng, &action);
    REQUIRE(action >= 0.0);
    REQUIRE(action < static_cast<double>(A));
    REQUIRE(action == std::floor(action));
    const auto a = static_cast<std::size_t>(action);
    ++count[a];
    if (i < 1000) CHECK(lp == Approx(std::log(target[a])).margin(1e-12));
  }
  for (std::size_t a = 0; a < A; ++a) {
    const double p = target[a];
    INFO("action " << a << " count " << count[a]);
    CHECK(std::abs(count[a] - n * p) < 5.0 * std::sqrt(n * p * (1 - p)));
  }
}

TEST_CASE("TabularSoftmaxPolicy: sampling is deterministic under a seed", "[policy]") {
  TabularSoftmaxPolicy policy(3, 4);
  const auto theta = random_theta(policy.num_params(), 9, 1.0);
  auto run = [&](std::uint64_t seed) {
    Rng rng(seed);
    std::vector<double> actions;
    for (int i = 0; i < 500; ++i) {
      const double obs = static_cast<double>(i % 3);
      double a = 0.0;
      policy.sample(theta.data(), &obs, rng, &a);
      actions.push_back(a);
    }
    return actions;
  };
  CHECK(run(42) == run(42));
  CHECK(run(42) != run(43));
}

TEST_CASE("TabularSoftmaxPolicy: no overflow for large parameters", "[policy]") {
  TabularSoftmaxPolicy policy(2, 4);
  SparseGradient grad;
  grad.reserve(policy.max_eligibility_nonzeros());
  // Row 0: all equal and huge (exp(800) overflows a double); row 1: spread over ±800.
  std::vector<double> theta = {800, 800, 800, 800, 800, 0, -800, 799};
  double probs[4];
  policy.probabilities(theta.data(), 0, probs);
  for (double p : probs) CHECK(p == Approx(0.25).margin(1e-15));
  policy.probabilities(theta.data(), 1, probs);
  const double p0 = 1.0 / (1.0 + std::exp(-1.0));
  CHECK(probs[0] == Approx(p0).epsilon(1e-13));
  CHECK(probs[3] == Approx(1.0 - p0).epsilon(1e-13));
  CHECK(probs[1] >= 0.0);
  CHECK(probs[1] < 1e-300);
  CHECK(probs[2] >= 0.0);
  for (double p : probs) CHECK(std::isfinite(p));

  for (std::size_t s = 0; s < 2; ++s) {
    for (std::size_t a = 0; a < 4; ++a) {
      const double obs = static_cast<double>(s), act = static_cast<double>(a);
      const double lp = policy.log_prob_and_eligibility(theta.data(), &obs, &act, grad);
      CHECK_FALSE(std::isnan(lp));
      CHECK(lp <= 0.0);
      for (std::size_t i = 0; i < grad.count; ++i) CHECK(std::isfinite(grad.value[i]));
    }
  }
  const double obs0 = 0.0, act0 = 2.0;
  CHECK(policy.log_prob(theta.data(), &obs0, &act0) == Approx(std::log(0.25)).margin(1e-13));
  // ln π of the likeliest action of row 1 is exact; action 1's ln π = 0 - 800 - ln(1 + e^-1)
  // is representable although π itself underflows, and a log-sum-exp implementation returns it.
  const double obs1 = 1.0, act_big = 0.0, act_tiny = 1.0;
  CHECK(policy.log_prob(theta.data(), &obs1, &act_big) == Approx(std::log(p0)).margin(1e-12));
  CHECK(policy.log_prob(theta.data(), &obs1, &act_tiny) == Approx(-800.0 - std::log1p(std::exp(-1.0))).epsilon(1e-12));

  Rng rng(1);
  for (int i = 0; i < 1000; ++i) {
    double a = -1.0;
    const double lp = policy.sample(theta.data(), &obs1, rng, &a);
    CHECK(std::isfinite(lp));
    CHECK((a == 0.0 || a == 3.0));
  }
}
