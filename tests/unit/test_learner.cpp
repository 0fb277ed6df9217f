// The learner of the paper's Figure 1 (learner.hpp): recursion, on-policy equivalence,
// expected update, variants, stream bookkeeping and refusal of bad input.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "chorus/environment.hpp"
#include "chorus/learner.hpp"
#include "chorus/maze.hpp"
#include "chorus/policy.hpp"
#include "chorus/random.hpp"
#include "chorus/tabular.hpp"
#include "chorus/transition.hpp"

using namespace chorus;

namespace {

const std::string kMazePath = std::string(CHORUS_SOURCE_DIR) + "/deploy/envs/kimura24.maze";

/// θ with independent N(0, scale²) entries.
std::vector<double> random_theta(std::size_t n, std::uint64_t seed, double scale) {
  Rng rng(seed);
  std::vector<double> theta(n);
  for (double& t : theta) t = scale * rng.normal();
  return theta;
}

/// Index drawn from the discrete distribution p[0..n).
std::size_t draw(const double* p, std::size_t n, Rng& rng) {
  const double u = rng.uniform();
  double c = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    c += p[i];
    if (u < c) return i;
  }
  return n - 1;
}

/// Action probabilities of state s under θ.
std::vector<double> probs_of(const TabularSoftmaxPolicy& policy, const std::vector<double>& theta, std::size_t s) {
  std::vector<double> p(policy.num_actions());
  policy.probabilities(theta.data(), s, p.data());
  return p;
}

/// Dense eligibility of (s, a) written here: 1 - P(a|s) at a, -P(k|s) at k != a, in row s.
std::vector<double> dense_eligibility(const TabularSoftmaxPolicy& policy, const std::vector<double>& theta,
                                      std::size_t s, std::size_t a) {
  const std::size_t A = policy.num_actions();
  std::vector<double> e(policy.num_params(), 0.0);
  const auto p = probs_of(policy, theta, s);
  for (std::size_t k = 0; k < A; ++k) e[s * A + k] = (k == a ? 1.0 : 0.0) - p[k];
  return e;
}

double l1(const std::vector<double>& v) {
  double n = 0.0;
  for (double x : v) n += std::abs(x);
  return n;
}

bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

/// One learner step from plain numbers.
void feed(Learner& learner, std::size_t s, std::size_t a, double pb, const std::vector<double>& rewards,
          std::int32_t behavior_policy = kInitialPolicy) {
  const double obs = static_cast<double>(s), act = static_cast<double>(a);
  learner.step(&obs, &act, pb, rewards.data(), behavior_policy);
}

/// A hand-made 3-state, 2-action MDP with a 2-channel reward; every chain is irreducible.
TabularMdp tiny_mdp() {
  TabularMdp m;
  m.num_states = 3;
  m.num_actions = 2;
  m.num_rewards = 2;
  m.outcomes = {{{0, 0.2}, {1, 0.5}, {2, 0.3}},  // s0 0
                {{0, 0.6}, {2, 0.4}},            // s0 1
                {{1, 0.3}, {2, 0.7}},            // s1 0
                {{0, 0.5}, {1, 0.5}},            // s1 1
                {{0, 0.9}, {2, 0.1}},            // s2 0
                {{1, 0.6}, {2, 0.4}}};           // s2 1
  // [(s * 2 + a) * 2 + k]
  m.rewards = {1.0, 0.0, 0.0, 2.0, 0.5, -1.0, 0.0, 0.3, -0.5, 1.5, 2.0, 0.0};
  m.check();
  return m;
}

std::size_t next_state(const TabularMdp& m, std::size_t s, std::size_t a, Rng& rng) {
  const auto& out = m.outcomes[s * m.num_actions + a];
  const double u = rng.uniform();
  double c = 0.0;
  for (const auto& o : out) {
    c += o.probability;
    if (u < c) return o.next_state;
  }
  return out.back().next_state;
}

/// Options with the paper's maze defaults except those given.
LearnerOptions options(double gamma = 0.9, double alpha = 0.01) {
  LearnerOptions o;
  o.gamma = gamma;
  o.alpha = alpha;
  return o;
}

/// Deterministic content of stream step `seq` (so overlapping batches agree): 3 states, 4
/// actions, uniform behavior, 2 reward channels.
struct StreamStep {
  double obs, action, pb;
  std::int32_t policy;
  double r0, r1;
};
StreamStep stream_step(std::uint64_t seq) {
  return {static_cast<double>(seq % 3), static_cast<double>((seq * 7 + seq / 3) % 4), 0.25, kInitialPolicy,
          (seq % 4 == 1) ? 1.0 : 0.0, 0.5};
}

TransitionBatch make_batch(std::uint64_t actor, std::uint32_t epoch, std::uint64_t first, std::size_t n) {
  TransitionBatch b;
  b.actor_id = actor;
  b.epoch = epoch;
  b.observation_dim = 1;
  b.action_dim = 1;
  b.num_rewards = 2;
  b.clear(first);
  for (std::size_t i = 0; i < n; ++i) {
    const StreamStep st = stream_step(first + i);
    b.observations.push_back(st.obs);
    b.actions.push_back(st.action);
    b.behavior_prob.push_back(st.pb);
    b.behavior_policy.push_back(st.policy);
    b.param_version.push_back(0);
    b.rewards.push_back(st.r0);
    b.rewards.push_back(st.r1);
  }
  return b;
}

/// Feeds stream steps [first, first + n) to a reference learner through step().
void feed_stream(Learner& learner, std::uint64_t first, std::size_t n) {
  for (std::uint64_t seq = first; seq < first + n; ++seq) {
    const StreamStep st = stream_step(seq);
    const double r[2] = {st.r0, st.r1};
    learner.step(&st.obs, &st.action, st.pb, r, st.policy);
  }
}

/// The two learners hold exactly the same state.
void require_same_state(const Learner& a, const Learner& b) {
  CHECK(a.theta() == b.theta());
  CHECK(a.trace() == b.trace());
  CHECK(a.averaged_update() == b.averaged_update());
  CHECK(a.likelihood_ratio() == b.likelihood_ratio());
}

/// Shape of the made-up stream: 3 states, 4 actions, 2 reward channels.
EnvShape small_shape(std::size_t num_actions = 4) {
  EnvShape shape;
  shape.name = "test";
  shape.observation_dim = 1;
  shape.num_states = 3;
  shape.action_dim = 1;
  shape.num_actions = num_actions;
  shape.reward_names = {"r0", "r1"};
  return shape;
}

/// A 3-state, 4-action learner fixture (channel 0 of 2).
struct Small {
  TabularSoftmaxPolicy policy{3, 4};
  EnvShape shape = small_shape();
};

/// Eq. 8: L(t) = Σ_{j<=t} γ^{t-j} Π_{k=j..t} ρ_k, for t the last step of `rho`.
double eq8_likelihood_ratio(const std::vector<double>& rho, double gamma) {
  const std::size_t t = rho.size() - 1;
  double L = 0.0;
  for (std::size_t j = 0; j <= t; ++j) {
    double term = std::pow(gamma, static_cast<double>(t - j));
    for (std::size_t k = j; k <= t; ++k) term *= rho[k];
    L += term;
  }
  return L;
}

/// ē(t) by Eq. 9 and by Eq. 10, and the absolute sum of Eq. 9's terms (`scale`), per component.
struct TraceSums {
  std::vector<double> eq9, eq10, scale;
};

/// The TraceSums at t, the last step of `rho`, from ρ(j), L(j) and the eligibilities e(j) of steps j <= t.
/// Eq. 9: ē(t) = Σ_{j<=t} γ^{t-j} (Π_{k=j+1..t} ρ_k) L(j) e(j).
/// Eq. 10: ē(t) = Σ_{j<=t} γ^{t-j} (Π_{k=j..t} ρ_k) (e(j) + ... + e(t)).
TraceSums trace_sums(const std::vector<double>& rho, const std::vector<double>& Lref,
                     const std::vector<std::vector<double>>& e, double gamma) {
  const std::size_t t = rho.size() - 1, n = e[0].size();
  TraceSums sums{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
  for (std::size_t j = 0; j <= t; ++j) {
    double w9 = std::pow(gamma, static_cast<double>(t - j)) * Lref[j];
    for (std::size_t k = j + 1; k <= t; ++k) w9 *= rho[k];
    const double w10 = w9 / Lref[j] * rho[j];
    for (std::size_t i = 0; i < n; ++i) {
      sums.eq9[i] += w9 * e[j][i];
      sums.scale[i] += std::abs(w9 * e[j][i]);
      double esum = 0.0;
      for (std::size_t m = j; m <= t; ++m) esum += e[m][i];
      sums.eq10[i] += w10 * esum;
    }
  }
  return sums;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// (a) L and ē against the explicit sums of Eq. 8-10.

TEST_CASE("Learner: L and the trace follow the explicit sums of Eq. 8-10 with theta fixed", "[learner]") {
  // Rewards 0 and b = 0 give Δθ = 0, so Δθ̄ = 0, the normalized step is skipped and θ never
  // moves: L and ē are then pure functions of the (ρ_t, e_t) sequence under a fixed π.
  TabularSoftmaxPolicy policy(3, 4);
  const double gamma = 0.9;
  Learner learner(policy, 0, 2, options(gamma));
  const auto theta = random_theta(policy.num_params(), 11, 1.0);
  learner.set_theta(theta);
  Rng rng(12);
  const std::size_t T = 60, n = policy.num_params();
  const std::vector<double> zero(2, 0.0);
  std::vector<double> rho, Lref;
  std::vector<std::vector<double>> e;
  for (std::size_t t = 0; t < T; ++t) {
    const std::size_t s = rng.uniform_int(3), a = rng.uniform_int(4);
    const double pb = 0.15 + 0.45 * rng.uniform();
    feed(learner, s, a, pb, zero);
    rho.push_back(probs_of(policy, theta, s)[a] / pb);
    e.push_back(dense_eligibility(policy, theta, s, a));

    const double L = eq8_likelihood_ratio(rho, gamma);
    Lref.push_back(L);
    INFO("step " << t);
    CHECK(learner.likelihood_ratio() == Approx(L).epsilon(1e-12));
    CHECK(learner.last_rho() == Approx(rho[t]).epsilon(1e-13));

    const TraceSums sums = trace_sums(rho, Lref, e, gamma);
    const auto& trace = learner.trace();
    REQUIRE(trace.size() == n);
    for (std::size_t i = 0; i < n; ++i) {
      // Both sums are rearrangements of the same terms, whose absolute sum is scale[i].
      const double tol = 1e-12 * sums.scale[i];
      CHECK(std::abs(trace[i] - sums.eq9[i]) <= tol);
      CHECK(std::abs(trace[i] - sums.eq10[i]) <= tol);
    }
  }
  CHECK(learner.theta() == theta);
  CHECK(l1(learner.averaged_update()) == 0.0);
  CHECK(learner.counters().steps_trained == T);

  // reset_trace() zeroes L and ē (and only those) and counts; the recursion restarts.
  const auto resets = learner.counters().trace_resets;
  learner.reset_trace();
  CHECK(learner.likelihood_ratio() == 0.0);
  CHECK(l1(learner.trace()) == 0.0);
  CHECK(learner.theta() == theta);
  CHECK(learner.counters().trace_resets == resets + 1);
  feed(learner, 1, 2, 0.5, zero);
  CHECK(learner.likelihood_ratio() == Approx(probs_of(policy, theta, 1)[2] / 0.5).epsilon(1e-13));
}

// ---------------------------------------------------------------------------------------
// (b) π' = π: the plain on-policy stochastic gradient method.

namespace {

/// Softmax of row s of a dense θ, written here.
std::vector<double> row_softmax(const std::vector<double>& theta, std::size_t s, std::size_t A) {
  std::vector<double> p(A);
  double mx = theta[s * A], z = 0.0;
  for (std::size_t k = 1; k < A; ++k) mx = std::max(mx, theta[s * A + k]);
  for (std::size_t k = 0; k < A; ++k) z += (p[k] = std::exp(theta[s * A + k] - mx));
  for (double& x : p) x /= z;
  return p;
}

/// Figure 1 with ρ = 1 written out on its own, dense, with its own softmax.
struct OnPolicyReference {
  std::size_t S, A;
  double gamma, alpha;
  std::vector<double> theta, trace, dbar;
  double L = 0.0;
  OnPolicyReference(std::size_t s, std::size_t a, double g, double al)
      : S(s), A(a), gamma(g), alpha(al), theta(s * a, 0.0), trace(s * a, 0.0), dbar(s * a, 0.0) {}
  void step(std::size_t s, std::size_t a, double r) {
    const auto p = row_softmax(theta, s, A);
    L = 1.0 + gamma * L;
    for (double& x : trace) x *= gamma;
    for (std::size_t k = 0; k < A; ++k) trace[s * A + k] += L * ((k == a ? 1.0 : 0.0) - p[k]);
    double norm = 0.0;
    for (std::size_t i = 0; i < trace.size(); ++i) {
      dbar[i] = r * trace[i] + gamma * dbar[i];
      norm += std::abs(dbar[i]);
    }
    if (norm > 0)
      for (std::size_t i = 0; i < theta.size(); ++i) theta[i] += alpha * dbar[i] / norm;
  }
};

/// Figure 1 off-policy with every variant of LearnerOptions, dense and literal.
struct FigureOneReference {
  std::size_t A;
  LearnerOptions opt;
  std::vector<double> theta, trace, dbar;
  double L = 0.0, b;
  FigureOneReference(std::size_t s, std::size_t a, LearnerOptions o)
      : A(a), opt(o), theta(s * a, 0.0), trace(s * a, 0.0), dbar(s * a, 0.0), b(o.baseline_value) {}
  void step(std::size_t s, std::size_t a, double pb, double r) {
    const double g = opt.gamma;
    const auto p = row_softmax(theta, s, A);
    double rho = p[a] / pb;
    if (opt.truncate > 0) rho = std::min(rho, opt.truncate);
    L = (1.0 + g * L) * rho;
    for (double& x : trace) x *= g * rho;
    for (std::size_t k = 0; k < A; ++k) trace[s * A + k] += L * ((k == a ? 1.0 : 0.0) - p[k]);
    double norm = 0.0;
    for (std::size_t i = 0; i < trace.size(); ++i) {
      dbar[i] = (r - b) * trace[i] + g * dbar[i];
      norm += std::abs(dbar[i]);
    }
    if (opt.step == StepRule::kPlain)
      for (std::size_t i = 0; i < theta.size(); ++i) theta[i] += opt.alpha * dbar[i];
    else if (norm > 0)
      for (std::size_t i = 0; i < theta.size(); ++i) theta[i] += opt.alpha * dbar[i] / norm;
    if (opt.baseline == BaselineKind::kAverage) b += opt.baseline_rate * (r - b);
  }
};

double max_abs_diff(const std::vector<double>& x, const std::vector<double>& y) {
  double worst = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::abs(x[i] - y[i]));
  return worst;
}

}  // namespace

TEST_CASE("Learner: with pi' = pi it is the plain on-policy stochastic gradient method", "[learner]") {
  const MazeLayout layout = MazeLayout::load(kMazePath);
  TabularSoftmaxPolicy policy(layout.num_states(), 4);
  const std::size_t task = 2;
  for (LearnerMode mode : {LearnerMode::kOffPolicy, LearnerMode::kOnPolicy}) {
    INFO("mode " << to_string(mode));
    LearnerOptions opt = options(0.9, 0.01);
    opt.mode = mode;
    Learner learner(policy, task, layout.num_tasks, opt);
    OnPolicyReference ref(layout.num_states(), 4, 0.9, 0.01);
    MazeEnvironment env(layout, 77);
    Rng rng(78);
    std::vector<double> rewards(layout.num_tasks);
    double goals = 0;
    const int N = 20000;
    for (int t = 0; t < N; ++t) {
      const double obs = env.observation()[0];
      const auto s = static_cast<std::size_t>(obs);
      const auto p = probs_of(policy, learner.theta(), s);
      const double act = static_cast<double>(draw(p.data(), 4, rng));
      const double pb = p[static_cast<std::size_t>(act)];
      env.step(&act, rewards.data());
      goals += rewards[task] > 0;
      learner.step(&obs, &act, pb, rewards.data(), static_cast<std::int32_t>(task));
      ref.step(s, static_cast<std::size_t>(act), rewards[task]);
    }
    REQUIRE(goals > 20);  // the run actually learned something
    REQUIRE(l1(ref.theta) > 1.0);
    CHECK(max_abs_diff(learner.theta(), ref.theta) < 1e-9);
    CHECK(learner.counters().steps_trained == static_cast<std::uint64_t>(N));
    CHECK(learner.counters().steps_skipped_other == 0);
  }
}

TEST_CASE("Learner: every variant follows a literal dense Figure 1 over a long off-policy stream", "[learner]") {
  // The behavior policy is fixed (not the learner's), so θ is read only at the checkpoints:
  // whatever the learner defers between steps must still add up to Figure 1.
  const MazeLayout layout = MazeLayout::load(kMazePath);
  TabularSoftmaxPolicy policy(layout.num_states(), 4);
  const auto theta_b = random_theta(policy.num_params(), 606, 1.0);
  const std::size_t task = 2;
  struct Variant {
    const char* what;
    LearnerOptions opt;
  };
  std::vector<Variant> variants;
  variants.push_back({"paper defaults", options(0.9, 0.01)});
  variants.push_back({"gamma 0.95, b = 1", options(0.95, 0.02)});
  variants.back().opt.baseline_value = 1.0;
  variants.push_back({"plain step", options(0.9, 1e-4)});
  variants.back().opt.step = StepRule::kPlain;
  variants.push_back({"truncate 1, average baseline", options(0.9, 0.01)});
  variants.back().opt.truncate = 1.0;
  variants.back().opt.baseline = BaselineKind::kAverage;
  variants.back().opt.baseline_rate = 0.01;
  for (const Variant& v : variants) {
    INFO(v.what);
    Learner learner(policy, task, layout.num_tasks, v.opt);
    FigureOneReference ref(layout.num_states(), 4, v.opt);
    MazeEnvironment env(layout, 607);
    Rng rng(608);
    std::vector<double> rewards(layout.num_tasks);
    int goals = 0;
    for (int t = 1; t <= 30000; ++t) {
      const double obs = env.observation()[0];
      const auto s = static_cast<std::size_t>(obs);
      const auto pb = row_softmax(theta_b, s, 4);
      const std::size_t a = draw(pb.data(), 4, rng);
      const double act = static_cast<double>(a);
      env.step(&act, rewards.data());
      goals += rewards[task] > 0;
      learner.step(&obs, &act, pb[a], rewards.data(), kInitialPolicy);
      ref.step(s, a, pb[a], rewards[task]);
      if (t % 5000 == 0) {
        INFO("step " << t);
        double scale = 1.0;
        for (double x : ref.theta) scale = std::max(scale, std::abs(x));
        CHECK(max_abs_diff(learner.theta(), ref.theta) < 1e-9 * scale);
        CHECK(max_abs_diff(learner.trace(), ref.trace) < 1e-9 * (1.0 + l1(ref.trace)));
        CHECK(learner.likelihood_ratio() == Approx(ref.L).epsilon(1e-9));
        CHECK(learner.baseline() == Approx(ref.b).epsilon(1e-9));
      }
    }
    REQUIRE(goals > 20);
    REQUIRE(l1(ref.theta) > 1.0);
  }
}

// ---------------------------------------------------------------------------------------
// (c) The expected update against the exact gradient (Eq. 12).

namespace {

/// Eq. 12's expected update of task k's learner: Σ_s d'(s) dV^π(s)/dθ, d' the stationary
/// distribution of the behavior policy (action probabilities `pib`), π the softmax of `theta`.
std::vector<double> expected_update(const TabularMdp& mdp, const TabularSoftmaxPolicy& policy,
                                    const std::vector<double>& theta, const std::vector<double>& pib, std::size_t k,
                                    double gamma) {
  const auto d_b = stationary_distribution(mdp, pib);
  const auto grads = value_gradients(mdp, policy, theta.data(), k, gamma);
  const std::size_t n = policy.num_params();
  std::vector<double> expected(n, 0.0);
  for (std::size_t s = 0; s < mdp.num_states; ++s)
    for (std::size_t i = 0; i < n; ++i) expected[i] += d_b[s] * grads[s][i];
  return expected;
}

/// The mean over batches of component i of the batch means, and its standard error.
struct BatchEstimate {
  double mean, se;
};
BatchEstimate batch_estimate(const std::vector<std::vector<double>>& means, std::size_t i) {
  const double batches = static_cast<double>(means.size());
  double m = 0.0, v = 0.0;
  for (const auto& batch : means) m += batch[i];
  m /= batches;
  for (const auto& batch : means) v += (batch[i] - m) * (batch[i] - m);
  return {m, std::sqrt(v / (batches - 1) / batches)};
}

}  // namespace

TEST_CASE("Learner: the long-run mean update is sum_s d'(s) dV^pi(s)/dtheta under pi' != pi", "[learner][slow]") {
  const std::size_t S = 3, A = 2, K = 2, k = 1;
  const double gamma = 0.8;
  const TabularMdp mdp = tiny_mdp();
  TabularSoftmaxPolicy policy(S, A);
  const std::vector<double> theta = {0.3, -0.3, -0.3, 0.3, 0.2, 0.7};       // target π
  const std::vector<double> theta_b = {-0.1, 0.2, 0.1, -0.2, 0.5, 0.2};      // behavior π'
  const auto pi = softmax_table(policy, theta.data());
  const auto pib = softmax_table(policy, theta_b.data());
  // Finite variance of the trace needs γ² E'[ρ²] < 1 in every state; keep a margin.
  for (std::size_t s = 0; s < S; ++s) {
    double m2 = 0.0;
    for (std::size_t a = 0; a < A; ++a) m2 += pi[s * A + a] * pi[s * A + a] / pib[s * A + a];
    REQUIRE(gamma * gamma * m2 < 0.8);
  }
  const std::vector<double> expected = expected_update(mdp, policy, theta, pib, k, gamma);

  // Learner fed zero rewards (θ stays put); Δθ_t = r_t ē_t is formed here from its trace.
  // A second learner told π' = π (ρ = 1, no importance weights) shows that the check can fail.
  LearnerOptions opt = options(gamma, 0.01);
  Learner learner(policy, k, K, opt), naive(policy, k, K, opt);
  learner.set_theta(theta);
  naive.set_theta(theta);
  Rng rng(99);
  const std::vector<double> zero(K, 0.0);
  const int batches = 100, per_batch = 40000;
  std::vector<std::vector<double>> means(batches, std::vector<double>(S * A, 0.0)), naive_means = means;
  std::size_t s = 0;
  for (int b = 0; b < batches; ++b) {
    for (int t = 0; t < per_batch; ++t) {
      const std::size_t a = draw(&pib[s * A], A, rng);
      const double r = mdp.rewards[(s * A + a) * K + k];
      feed(learner, s, a, pib[s * A + a], zero);
      feed(naive, s, a, pi[s * A + a], zero);
      const auto& tr = learner.trace();
      const auto& tn = naive.trace();
      for (std::size_t i = 0; i < S * A; ++i) {
        means[b][i] += r * tr[i];
        naive_means[b][i] += r * tn[i];
      }
      s = next_state(mdp, s, a, rng);
    }
    for (std::size_t i = 0; i < S * A; ++i) {
      means[b][i] /= per_batch;
      naive_means[b][i] /= per_batch;
    }
  }
  REQUIRE(learner.theta() == theta);
  double naive_distance = 0.0;  // largest discrepancy of the naive estimate, in standard errors
  for (std::size_t i = 0; i < S * A; ++i) {
    const BatchEstimate est = batch_estimate(means, i), naive_est = batch_estimate(naive_means, i);
    INFO("component " << i << ": mean " << est.mean << " expected " << expected[i] << " se " << est.se);
    CHECK(std::abs(est.mean - expected[i]) < 5.0 * est.se);
    CHECK(est.se < 0.05 * l1(expected));  // the estimate is precise enough to mean something
    naive_distance = std::max(naive_distance, std::abs(naive_est.mean - expected[i]) / naive_est.se);
  }
  CHECK(naive_distance > 10.0);
}

// ---------------------------------------------------------------------------------------
// (d) Step rules, truncation, baselines, modes, stream bookkeeping, bad input.

TEST_CASE_METHOD(Small, "Learner: the normalized step moves theta by exactly alpha in L1", "[learner]") {
  LearnerOptions opt = options(0.9, 0.05);
  Learner learner(policy, 0, 2, opt);
  const std::vector<double> zero = {0.0, 0.0}, reward = {1.0, 0.0};
  // Δθ̄ = 0: no movement at all.
  for (int i = 0; i < 5; ++i) feed(learner, static_cast<std::size_t>(i % 3), 1, 0.25, zero);
  CHECK(l1(learner.theta()) == 0.0);
  CHECK(l1(learner.averaged_update()) == 0.0);
  Rng rng(5);
  for (int t = 0; t < 30; ++t) {
    const auto before = learner.theta();
    const auto dbar_before = learner.averaged_update();
    const std::size_t s = rng.uniform_int(3), a = rng.uniform_int(4);
    const auto& r = (t < 10 && t % 2 == 0) ? reward : zero;
    feed(learner, s, a, 0.2 + 0.5 * rng.uniform(), r);
    const auto& dbar = learner.averaged_update();
    const auto& trace = learner.trace();
    std::vector<double> moved(before.size());
    for (std::size_t i = 0; i < before.size(); ++i) {
      moved[i] = learner.theta()[i] - before[i];
      // Δθ̄_t = (r - b) ē_t + γ Δθ̄_{t-1}
      CHECK(dbar[i] == Approx(r[0] * trace[i] + 0.9 * dbar_before[i]).margin(1e-15));
    }
    INFO("step " << t);
    REQUIRE(l1(dbar) > 0.0);
    CHECK(l1(moved) == Approx(0.05).epsilon(1e-9));
    const double norm = l1(dbar);
    for (std::size_t i = 0; i < moved.size(); ++i) CHECK(moved[i] == Approx(0.05 * dbar[i] / norm).margin(1e-12));
  }
}

TEST_CASE_METHOD(Small, "Learner: the plain step moves theta by alpha times the averaged update", "[learner]") {
  LearnerOptions opt = options(0.9, 0.05);
  opt.step = StepRule::kPlain;
  Learner learner(policy, 1, 2, opt);
  feed(learner, 0, 0, 0.25, {0.0, 0.0});
  CHECK(l1(learner.theta()) == 0.0);
  Rng rng(6);
  for (int t = 0; t < 20; ++t) {
    const auto before = learner.theta();
    feed(learner, rng.uniform_int(3), rng.uniform_int(4), 0.25, {0.0, t % 3 == 0 ? 2.0 : 0.0});
    const auto& dbar = learner.averaged_update();
    for (std::size_t i = 0; i < before.size(); ++i)
      CHECK(learner.theta()[i] - before[i] == Approx(0.05 * dbar[i]).margin(1e-14));
  }
  CHECK(l1(learner.theta()) > 0.0);
}

TEST_CASE_METHOD(Small, "Learner: truncation caps the importance weight", "[learner]") {
  const std::vector<double> zero = {0.0, 0.0};
  SECTION("truncate = 1.5") {
    LearnerOptions opt = options(0.9, 0.01);
    opt.truncate = 1.5;
    Learner learner(policy, 0, 2, opt);
    // θ = 0 stays (zero rewards): π = 1/4, so π' = 0.1 gives ρ = 2.5 > 1.5 and π' = 0.5 gives
    // ρ = 0.5. The capped ρ̄ is used everywhere: in L and in the decay of ē.
    const struct {
      std::size_t s, a;
      double pb, rho_bar;
    } steps[] = {{0, 2, 0.1, 1.5}, {1, 3, 0.1, 1.5}, {0, 1, 0.5, 0.5}, {2, 0, 0.1, 1.5}};
    double L = 0.0;
    std::vector<double> trace(policy.num_params(), 0.0);
    for (const auto& st : steps) {
      feed(learner, st.s, st.a, st.pb, zero);
      L = (1.0 + 0.9 * L) * st.rho_bar;
      const auto e = dense_eligibility(policy, learner.theta(), st.s, st.a);
      for (std::size_t i = 0; i < trace.size(); ++i) trace[i] = L * e[i] + 0.9 * st.rho_bar * trace[i];
      CHECK(learner.last_rho() == Approx(st.rho_bar).epsilon(1e-15));
      CHECK(learner.likelihood_ratio() == Approx(L).epsilon(1e-14));
      for (std::size_t i = 0; i < trace.size(); ++i) CHECK(learner.trace()[i] == Approx(trace[i]).margin(1e-14));
    }
  }
  SECTION("truncation off") {
    Learner learner(policy, 0, 2, options());
    feed(learner, 0, 2, 0.1, zero);
    CHECK(learner.last_rho() == Approx(2.5).epsilon(1e-14));
    CHECK(learner.likelihood_ratio() == Approx(2.5).epsilon(1e-14));
  }
}

TEST_CASE_METHOD(Small, "Learner: baselines", "[learner]") {
  SECTION("constant b enters the update: r = b gives no update") {
    LearnerOptions opt = options();
    opt.baseline_value = 3.0;
    Learner learner(policy, 0, 2, opt);
    CHECK(learner.baseline() == 3.0);
    for (int t = 0; t < 10; ++t) feed(learner, static_cast<std::size_t>(t % 3), static_cast<std::size_t>(t % 4), 0.25, {3.0, 7.0});
    CHECK(learner.baseline() == 3.0);
    CHECK(l1(learner.averaged_update()) == 0.0);
    CHECK(l1(learner.theta()) == 0.0);
    CHECK(l1(learner.trace()) > 0.0);
    feed(learner, 0, 0, 0.25, {4.0, 0.0});
    CHECK(l1(learner.theta()) == Approx(0.01).epsilon(1e-9));
  }
  SECTION("average b follows the running average of this task's reward") {
    LearnerOptions opt = options();
    opt.baseline = BaselineKind::kAverage;
    opt.baseline_value = 2.0;
    opt.baseline_rate = 0.1;
    Learner learner(policy, 1, 2, opt);
    CHECK(learner.baseline() == 2.0);
    Rng rng(8);
    double b = 2.0;
    for (int t = 0; t < 200; ++t) {
      const double r = 10.0 * rng.uniform();
      feed(learner, rng.uniform_int(3), rng.uniform_int(4), 0.25, {-50.0, r});
      b += 0.1 * (r - b);
      CHECK(learner.baseline() == Approx(b).epsilon(1e-12));
    }
  }
}

TEST_CASE_METHOD(Small, "Learner: on-policy mode learns only from its own steps and resets at discontinuities",
                 "[learner]") {
  LearnerOptions opt = options();
  opt.mode = LearnerMode::kOnPolicy;
  Learner learner(policy, 1, 2, opt);
  Learner offpolicy(policy, 1, 2, options());
  const std::vector<double> r = {5.0, 1.0};
  auto own = [&](Learner& l, std::size_t s, std::size_t a, std::int32_t id) {
    feed(l, s, a, probs_of(policy, l.theta(), s)[a], r, id);
  };
  own(learner, 0, 1, 1);
  own(learner, 1, 2, 1);
  CHECK(learner.counters().steps_trained == 2);
  CHECK(learner.likelihood_ratio() == Approx(1.0 + 0.9).epsilon(1e-13));
  const auto theta = learner.theta();
  const auto resets = learner.counters().trace_resets;
  own(learner, 2, 3, 0);
  own(learner, 0, 0, kInitialPolicy);
  CHECK(learner.counters().steps_skipped_other == 2);
  CHECK(learner.counters().steps_trained == 2);
  CHECK(learner.theta() == theta);
  own(learner, 2, 1, 1);
  CHECK(learner.counters().steps_trained == 3);
  CHECK(learner.counters().trace_resets == resets + 1);  // one discontinuity, one reset
  CHECK(learner.likelihood_ratio() == Approx(1.0).epsilon(1e-13));

  const struct {
    std::size_t s, a;
    std::int32_t id;
  } same_steps[] = {{0, 1, 1}, {1, 2, 1}, {2, 3, 0}, {0, 0, kInitialPolicy}, {2, 1, 1}};
  for (const auto& st : same_steps) own(offpolicy, st.s, st.a, st.id);
  CHECK(offpolicy.counters().steps_trained == 5);
  CHECK(offpolicy.counters().steps_skipped_other == 0);
}

TEST_CASE_METHOD(Small, "Learner::consume: gaps, epochs and duplicates", "[learner]") {
  Learner learner(policy, 0, 2, options()), ref(policy, 0, 2, options());
  REQUIRE(learner.next_seq() == 0);
  REQUIRE(learner.consume(make_batch(1, 0, 0, 10), shape) == BatchProblem::kOk);
  feed_stream(ref, 0, 10);
  require_same_state(learner, ref);
  CHECK(learner.next_seq() == 10);
  CHECK(learner.counters().steps_trained == 10);
  const LearnerCounters c0 = learner.counters();

  SECTION("a gap resets the trace and is counted") {
    REQUIRE(learner.consume(make_batch(1, 0, 15, 5), shape) == BatchProblem::kOk);
    ref.reset_trace();
    feed_stream(ref, 15, 5);
    require_same_state(learner, ref);
    CHECK(learner.next_seq() == 20);
    CHECK(learner.counters().gaps == c0.gaps + 1);
    CHECK(learner.counters().steps_missed == c0.steps_missed + 5);
    CHECK(learner.counters().trace_resets == c0.trace_resets + 1);
    CHECK(learner.counters().steps_trained == 15);
  }
  SECTION("a new epoch resets the trace and is counted; its steps are not duplicates") {
    REQUIRE(learner.consume(make_batch(1, 1, 0, 6), shape) == BatchProblem::kOk);
    ref.reset_trace();
    feed_stream(ref, 0, 6);
    require_same_state(learner, ref);
    CHECK(learner.next_seq() == 6);
    CHECK(learner.counters().epoch_changes == c0.epoch_changes + 1);
    CHECK(learner.counters().trace_resets == c0.trace_resets + 1);
    CHECK(learner.counters().duplicates == c0.duplicates);
    CHECK(learner.counters().gaps == c0.gaps);
    SECTION("so does a new actor") {
      REQUIRE(learner.consume(make_batch(2, 1, 0, 4), shape) == BatchProblem::kOk);
      ref.reset_trace();
      feed_stream(ref, 0, 4);
      require_same_state(learner, ref);
      CHECK(learner.counters().epoch_changes == c0.epoch_changes + 2);
      CHECK(learner.counters().trace_resets == c0.trace_resets + 2);
    }
  }
  SECTION("steps already seen are skipped without a reset") {
    REQUIRE(learner.consume(make_batch(1, 0, 5, 10), shape) == BatchProblem::kOk);  // 5..9 seen
    feed_stream(ref, 10, 5);
    require_same_state(learner, ref);
    CHECK(learner.next_seq() == 15);
    CHECK(learner.counters().duplicates == c0.duplicates + 5);
    CHECK(learner.counters().steps_trained == 15);
    CHECK(learner.counters().trace_resets == c0.trace_resets);
    REQUIRE(learner.consume(make_batch(1, 0, 0, 10), shape) == BatchProblem::kOk);  // all seen
    require_same_state(learner, ref);
    CHECK(learner.next_seq() == 15);
    CHECK(learner.counters().duplicates == c0.duplicates + 15);
    CHECK(learner.counters().gaps == c0.gaps);
  }
}

namespace {

/// A spoilt copy of a good 5-step batch and the problem validate_batch() must find in it.
struct BadBatch {
  const char* what;
  void (*spoil)(TransitionBatch&);
  BatchProblem expected;
};
const BadBatch kBadBatches[] = {
    {"action missing", [](TransitionBatch& b) { b.actions.pop_back(); }, BatchProblem::kInconsistentSizes},
    {"reward extra", [](TransitionBatch& b) { b.rewards.push_back(0.0); }, BatchProblem::kInconsistentSizes},
    {"wrong num_rewards", [](TransitionBatch& b) { b.num_rewards = 3; }, BatchProblem::kWrongShape},
    {"wrong observation_dim", [](TransitionBatch& b) { b.observation_dim = 2; }, BatchProblem::kWrongShape},
    {"state out of range", [](TransitionBatch& b) { b.observations[2] = 3.0; }, BatchProblem::kBadObservation},
    {"state not an index", [](TransitionBatch& b) { b.observations[2] = 1.5; }, BatchProblem::kBadObservation},
    {"negative state", [](TransitionBatch& b) { b.observations[0] = -1.0; }, BatchProblem::kBadObservation},
    {"action out of range", [](TransitionBatch& b) { b.actions[1] = 4.0; }, BatchProblem::kBadAction},
    {"action not an index", [](TransitionBatch& b) { b.actions[1] = 0.5; }, BatchProblem::kBadAction},
    {"policy ids short", [](TransitionBatch& b) { b.behavior_policy.pop_back(); }, BatchProblem::kInconsistentSizes},
    {"versions short", [](TransitionBatch& b) { b.param_version.pop_back(); }, BatchProblem::kInconsistentSizes},
    {"NaN reward", [](TransitionBatch& b) { b.rewards[3] = std::numeric_limits<double>::quiet_NaN(); },
     BatchProblem::kNonFinite},
    {"inf observation", [](TransitionBatch& b) { b.observations[1] = std::numeric_limits<double>::infinity(); },
     BatchProblem::kNonFinite},
    {"NaN action", [](TransitionBatch& b) { b.actions[4] = std::numeric_limits<double>::quiet_NaN(); },
     BatchProblem::kNonFinite},
    {"behavior prob 0", [](TransitionBatch& b) { b.behavior_prob[2] = 0.0; }, BatchProblem::kBadBehaviorProb},
    {"behavior prob < 0", [](TransitionBatch& b) { b.behavior_prob[2] = -0.25; }, BatchProblem::kBadBehaviorProb},
    {"behavior prob > 1", [](TransitionBatch& b) { b.behavior_prob[2] = 1.5; }, BatchProblem::kBadBehaviorProb},
    {"policy id too big", [](TransitionBatch& b) { b.behavior_policy[1] = kMaxPolicyId; }, BatchProblem::kBadPolicyId},
    {"policy id < -1", [](TransitionBatch& b) { b.behavior_policy[1] = -2; }, BatchProblem::kBadPolicyId},
    {"signals of another width", [](TransitionBatch& b) { b.num_signals = 1; b.signals.assign(b.size(), 0.0); },
     BatchProblem::kBadSignals},
    {"signals short", [](TransitionBatch& b) { b.num_signals = 5; b.signals.assign(5 * b.size() - 1, 0.0); },
     BatchProblem::kBadSignals},
};

}  // namespace

TEST_CASE_METHOD(Small, "Learner::consume refuses bad batches and leaves theta alone", "[learner]") {
  Learner learner(policy, 0, 2, options());
  REQUIRE(learner.consume(make_batch(1, 0, 0, 10), shape) == BatchProblem::kOk);
  const auto theta = learner.theta();
  const auto trace = learner.trace();
  const double L = learner.likelihood_ratio();
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::uint64_t bad = learner.counters().bad_batches;
  for (const BadBatch& c : kBadBatches) {
    INFO(c.what);
    TransitionBatch b = make_batch(1, 0, 10, 5);
    c.spoil(b);
    CHECK(validate_batch(b, shape) == c.expected);
    CHECK(learner.consume(b, shape) == c.expected);
    CHECK(learner.counters().bad_batches == ++bad);
    CHECK(learner.theta() == theta);
    CHECK(learner.trace() == trace);
    CHECK(learner.likelihood_ratio() == L);
    CHECK(learner.next_seq() == 10);
    CHECK(learner.counters().steps_trained == 10);
  }
  // A NaN or infinite behavior probability is refused too (either reason is right).
  for (double pb : {nan, inf}) {
    TransitionBatch b = make_batch(1, 0, 10, 5);
    b.behavior_prob[0] = pb;
    const BatchProblem p = learner.consume(b, shape);
    CHECK((p == BatchProblem::kNonFinite || p == BatchProblem::kBadBehaviorProb));
    CHECK(learner.theta() == theta);
  }
  // Densities (continuous actions) may exceed 1.
  TransitionBatch dense = make_batch(1, 0, 10, 5);
  dense.behavior_prob[2] = 1.5;
  CHECK(validate_batch(dense, small_shape(0)) == BatchProblem::kOk);
  CHECK(validate_batch(dense, shape) == BatchProblem::kBadBehaviorProb);
  CHECK(std::string(to_string(BatchProblem::kOk)).size() > 0);
  // The stream goes on where it was: the good batch 10.. is no gap.
  REQUIRE(learner.consume(make_batch(1, 0, 10, 5), shape) == BatchProblem::kOk);
  CHECK(learner.counters().gaps == 0);
  CHECK(learner.next_seq() == 15);
}

TEST_CASE_METHOD(Small, "Learner: a non-finite value never reaches theta", "[learner]") {
  // π' = 1e-300 is a valid probability, but ρ ≈ 2.5e299. Either L overflows (second such step)
  // or, with a large but finite reward, the update (r - b) ē overflows while L is finite.
  const struct {
    const char* what;
    std::size_t steps;
    double reward;
  } cases[] = {{"L overflows", 6, 100.0}, {"the update overflows", 1, 1e10}};
  for (const auto& c : cases)
    for (StepRule rule : {StepRule::kNormalized, StepRule::kPlain}) {
      INFO(c.what << ", step rule " << to_string(rule));
      LearnerOptions opt = options();
      opt.step = rule;
      Learner learner(policy, 0, 2, opt);
      TransitionBatch b = make_batch(1, 0, 0, c.steps);
      for (double& pb : b.behavior_prob) pb = 1e-300;
      for (std::size_t i = 0; i < b.size(); ++i) b.rewards[2 * i] = c.reward;
      CHECK(learner.consume(b, shape) == BatchProblem::kOk);
      CHECK(all_finite(learner.theta()));
      CHECK(all_finite(learner.averaged_update()));
      CHECK(learner.counters().nonfinite_updates > 0);
      // Learning goes on afterwards.
      const auto theta = learner.theta();
      CHECK(learner.consume(make_batch(1, 0, c.steps, 20), shape) == BatchProblem::kOk);
      CHECK(all_finite(learner.theta()));
      CHECK(learner.theta() != theta);
      CHECK(all_finite(learner.trace()));
    }
}

TEST_CASE("LearnerOptions: validation, parsing and description", "[learner]") {
  CHECK_NOTHROW(LearnerOptions{}.validate());
  auto bad = [](void (*spoil)(LearnerOptions&)) {
    LearnerOptions o;
    spoil(o);
    return o;
  };
  const LearnerOptions invalid[] = {
      bad([](LearnerOptions& o) { o.gamma = 1.0; }),       bad([](LearnerOptions& o) { o.gamma = -0.1; }),
      bad([](LearnerOptions& o) { o.alpha = -1.0; }),
      bad([](LearnerOptions& o) { o.baseline = BaselineKind::kAverage, o.baseline_rate = 0.0; }),
      bad([](LearnerOptions& o) { o.baseline = BaselineKind::kAverage, o.baseline_rate = 1.5; }),
      bad([](LearnerOptions& o) { o.truncate = -1.0; }),
      bad([](LearnerOptions& o) { o.alpha = std::numeric_limits<double>::quiet_NaN(); }),
  };
  TabularSoftmaxPolicy policy(2, 2);
  for (const LearnerOptions& o : invalid) {
    CHECK_THROWS_AS(o.validate(), InputError);
    CHECK_THROWS_AS(Learner(policy, 0, 1, o), InputError);
  }
  CHECK(parse_learner_mode("offpolicy") == LearnerMode::kOffPolicy);
  CHECK(parse_learner_mode("onpolicy") == LearnerMode::kOnPolicy);
  CHECK(parse_step_rule("normalized") == StepRule::kNormalized);
  CHECK(parse_step_rule("plain") == StepRule::kPlain);
  CHECK(parse_baseline("constant") == BaselineKind::kConstant);
  CHECK(parse_baseline("average") == BaselineKind::kAverage);
  CHECK_THROWS_AS(parse_learner_mode("sideways"), InputError);
  CHECK_THROWS_AS(parse_step_rule(""), InputError);
  CHECK_THROWS_AS(parse_baseline("median"), InputError);
  for (LearnerMode m : {LearnerMode::kOffPolicy, LearnerMode::kOnPolicy}) CHECK(parse_learner_mode(to_string(m)) == m);
  for (StepRule r : {StepRule::kNormalized, StepRule::kPlain}) CHECK(parse_step_rule(to_string(r)) == r);
  for (BaselineKind k : {BaselineKind::kConstant, BaselineKind::kAverage}) CHECK(parse_baseline(to_string(k)) == k);
  LearnerOptions o;
  o.step = StepRule::kPlain;
  o.truncate = 2.0;
  const std::string d = o.describe();
  CHECK(d.find("plain") != std::string::npos);
  CHECK(d.find("offpolicy") != std::string::npos);
  CHECK(d != LearnerOptions{}.describe());
}

TEST_CASE_METHOD(Small, "Learner: alpha = 0 freezes theta but keeps the traces", "[learner]") {
  LearnerOptions opt = options(0.9, 0.0);
  REQUIRE_NOTHROW(opt.validate());
  Learner learner(policy, 0, 2, opt);
  Rng rng(3);
  for (int t = 0; t < 50; ++t) feed(learner, rng.uniform_int(3), rng.uniform_int(4), 0.3, {1.0, 0.0});
  CHECK(l1(learner.theta()) == 0.0);
  CHECK(l1(learner.averaged_update()) > 0.0);
  CHECK(learner.likelihood_ratio() > 0.0);
}

TEST_CASE_METHOD(Small, "Learner::take_window reports the importance weights since the last call", "[learner]") {
  Learner learner(policy, 1, 2, options());
  // θ stays 0 (zero reward on channel 1 with b = 0), so π = 1/4 and ρ = 0.25 / π'.
  const double pbs[] = {0.5, 0.125, 0.25, 0.1};
  double sum = 0.0, sum_sq = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    feed(learner, i % 3, i, pbs[i], {3.0, 0.0});
    const double rho = 0.25 / pbs[i];
    sum += rho;
    sum_sq += rho * rho;
  }
  const WeightWindow w = learner.take_window();
  CHECK(w.steps == 4);
  CHECK(w.sum_rho == Approx(sum).epsilon(1e-14));
  CHECK(w.sum_rho_sq == Approx(sum_sq).epsilon(1e-14));
  CHECK(w.max_rho == Approx(2.5).epsilon(1e-14));
  CHECK(w.mean_rho() == Approx(sum / 4).epsilon(1e-14));
  CHECK(w.effective_sample_size() == Approx(sum * sum / sum_sq).epsilon(1e-14));
  CHECK(w.mean_reward() == 0.0);  // this task's channel, not channel 0
  const WeightWindow empty = learner.take_window();
  CHECK(empty.steps == 0);
  CHECK(empty.mean_rho() == 0.0);
  CHECK(empty.effective_sample_size() == 0.0);
}

TEST_CASE_METHOD(Small, "Learner: an average baseline decaying to subnormal values never puts NaN in theta",
                 "[learner]") {
  // One reward, then none: b = (1 - rate)^t decays to subnormal numbers, the advantage -b with
  // it, and so |Δθ̄|₁ (a documented option, rate 0.1, about 7000 steps without a reward). The
  // normalized step's α / |Δθ̄|₁ then overflows; that must not reach θ.
  for (double rate : {0.1, 0.05}) {
    INFO("baseline rate " << rate);
    LearnerOptions opt = options();
    opt.baseline = BaselineKind::kAverage;
    opt.baseline_rate = rate;
    Learner learner(policy, 0, 2, opt);
    Rng rng(21);
    bool finite = true;
    for (int t = 0; t < 16000 && finite; ++t) {
      feed(learner, rng.uniform_int(3), rng.uniform_int(4), 0.25, {t == 0 ? 1.0 : 0.0, 0.0});
      if (t % 500 == 0 || t > 6500) finite = all_finite(learner.theta());
    }
    CHECK(finite);
    CHECK(learner.baseline() < 1e-300);  // the regime was reached
    // And learning resumes with the next reward.
    const auto theta = learner.theta();
    feed(learner, 0, 1, 0.25, {5.0, 0.0});
    CHECK(all_finite(learner.theta()));
    CHECK(learner.theta() != theta);
  }
}
