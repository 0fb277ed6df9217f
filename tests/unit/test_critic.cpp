// The critic estimator (Estimator::kCritic): DifferentialCritic and the Learner's actor-critic
// step held to plain dense references written here, on the maze's tabular policy and the
// crawler's Gaussian policy; checkpoints; and the per-decision importance-weighted TD update
// is unbiased where the design says it is (docs/learning.md), with a negative control.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "chorus/actor.hpp"
#include "chorus/checkpoint.hpp"
#include "chorus/critic.hpp"
#ifdef CHORUS_HAVE_BULLET
#include "chorus/gaussian_policy.hpp"
#endif
#include "chorus/learner.hpp"
#include "chorus/learner_settings.hpp"
#include "chorus/linear_gaussian_policy.hpp"
#include "chorus/maze.hpp"
#include "chorus/registry.hpp"
#include "policy_test_support.hpp"
#include "stream_test_support.hpp"

using namespace chorus;

namespace {

double max_abs_difference(const std::vector<double>& x, const std::vector<double>& y) {
  REQUIRE(x.size() == y.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::fabs(x[i] - y[i]));
  return worst;
}

double dot(const std::vector<double>& w, const std::vector<double>& x) {
  double v = 0.0;
  for (std::size_t i = 0; i < w.size(); ++i) v += w[i] * x[i];
  return v;
}

/// Differential TD(λ) with per-decision weights, dense, exactly as docs/learning.md writes it.
struct DenseCritic {
  CriticOptions options;
  std::vector<double> w, z;
  double rbar = 0.0;
  DenseCritic(std::size_t n, CriticOptions o) : options(o), w(n, 0.0), z(n, 0.0) {}
  double delta(const std::vector<double>& x, double r, const std::vector<double>& x_next) const {
    return r - rbar + dot(w, x_next) - dot(w, x);
  }
  void update(const std::vector<double>& x, double rho, double d) {
    for (std::size_t i = 0; i < w.size(); ++i) z[i] = rho * (options.lambda * z[i] + x[i]);
    for (std::size_t i = 0; i < w.size(); ++i) w[i] += options.step * d * z[i];
    rbar += options.rate_ratio * options.step * rho * d;
  }
  void reset() { std::fill(z.begin(), z.end(), 0.0); }
};


/// The critic estimator of the Learner, dense: the step of s_t is taken when s_{t+1} arrives.
struct DenseActorCritic {
  const Policy& policy;
  LearnerOptions options;
  std::size_t task;
  DenseCritic critic;
  std::vector<double> theta, z_theta, rms;
  bool exact_eligibility = false;  // true: the policy's own ∂ ln π instead of finite differences
  bool pending = false, broken = false;
  std::vector<double> pending_e, pending_x;
  double pending_rho = 0.0, pending_r = 0.0, pending_scale = 1.0;
  std::uint64_t steps = 0;  // step() calls before the current one: t of α_t = α / (1 + t / τ)

  DenseActorCritic(const Policy& p, LearnerOptions o, std::size_t k)
      : policy(p), options(o), task(k), critic(p.num_value_features(), o.critic), theta(p.initial_params()),
        z_theta(theta.size(), 0.0), rms(theta.size(), 0.0) {}
  std::vector<double> features(const double* obs) const {
    SparseGradient x;
    x.reserve(policy.max_value_features());
    policy.value_features(obs, x);
    return test::dense(x, policy.num_value_features());
  }
  void close(const std::vector<double>& x_next) {
    if (!pending) return;
    pending = false;
    const double d = critic.delta(pending_x, pending_r, x_next);
    critic.update(pending_x, pending_rho, d);
    // z_θ ← ρ̄ (λ_θ z_θ + e), multiplied out in the Learner's order, (ρ̄ λ_θ) z_θ + ρ̄ e: an entry
    // outside e decays toward 0 and underflows after some thousand steps, and whether it is
    // exactly 0 decides whether RMSProp touches its v (g = 0 is skipped). Written as ρ̄ (λ_θ z_θ),
    // the rounding in the subnormal range makes it 0 a step earlier or later than the Learner's,
    // v differs by a factor d, and θ by ~1e-3 from then on (seen at α 0.01 over 6000 steps).
    for (std::size_t i = 0; i < theta.size(); ++i)
      z_theta[i] = (pending_rho * options.actor_lambda) * z_theta[i] + pending_rho * pending_e[i];
    const double alpha =
        pending_scale * (options.alpha_decay > 0
                             ? options.alpha / (1.0 + static_cast<double>(steps) / options.alpha_decay)
                             : options.alpha);
    for (std::size_t i = 0; i < theta.size(); ++i) {
      const double g = d * z_theta[i];
      // The state-independent tail (the Gaussian's σ) steps at s α with its own ε.
      const bool sigma = i >= policy.state_independent_begin();
      const double a = sigma ? alpha * options.sigma_alpha_scale : alpha;
      const double eps =
          sigma && options.sigma_rms_eps > 0 ? options.sigma_rms_eps : options.actor_rms_eps;
      if (options.actor_rms == 0.0) {
        theta[i] += a * g;
      } else if (g != 0.0 && options.actor_rms_moment == RmsMoment::kPlain) {
        // RMSProp: v ← D v + (1 − D) g², θ += α g / (√v + ε)
        rms[i] = options.actor_rms * rms[i] + (1.0 - options.actor_rms) * g * g;
        theta[i] += a * g / (std::sqrt(rms[i]) + eps);
      } else if (g != 0.0) {
        // Importance-weighted mean square of the target's gradient u = g / ρ̄, weight ρ̄:
        // v ← (1 − (1 − D) ρ̄) v + (1 − D) ρ̄ u², θ += α g / (√v + ε)
        const double w = (1.0 - options.actor_rms) * pending_rho, u = g / pending_rho;
        rms[i] = (1.0 - w) * rms[i] + w * u * u;
        theta[i] += a * g / (std::sqrt(rms[i]) + eps);
      }
    }
  }
  void reset() {
    critic.reset();
    std::fill(z_theta.begin(), z_theta.end(), 0.0);
    pending = false;
  }
  void step(const double* obs, const double* action, double pb, const double* rewards, int who) {
    if (options.sigma_lift_at > 0.0 && static_cast<double>(steps) == options.sigma_lift_at)
      test::lift_spreads(policy, theta, options.sigma_lift_to);
    const std::vector<double> x = features(obs);
    if (options.mode == LearnerMode::kOnPolicy) {
      if (who != static_cast<int>(task)) {
        close(x);
        broken = true;
        ++steps;
        return;
      }
      if (broken) reset();
      broken = false;
    }
    double rho = std::exp(policy.log_prob(theta.data(), obs, action)) / pb;
    if (options.truncate > 0) rho = std::min(rho, options.truncate);
    std::vector<double> e;
    if (exact_eligibility) {
      SparseGradient g;
      g.reserve(policy.max_eligibility_nonzeros());
      policy.log_prob_and_eligibility(theta.data(), obs, action, g);
      e = test::dense(g, theta.size());
    } else {
      e = test::numeric_eligibility(policy, theta, obs, action);
    }
    if (who != static_cast<int>(task))  // another policy chose this step: κ e (--other-policy-scale)
      for (double& value : e) value *= options.other_policy_scale;
    close(x);
    ++steps;
    pending = true;
    pending_e = e;
    pending_x = x;
    pending_rho = rho;
    pending_r = rewards[task];
    const bool scaled = who != static_cast<int>(task) && static_cast<double>(steps - 1) >= options.other_step_from;
    pending_scale = scaled ? options.other_step_scale : 1.0;  // steps − 1: this step's t
  }
};

LearnerOptions critic_options(double alpha, double truncate, double critic_lambda, double actor_lambda) {
  LearnerOptions o;
  o.estimator = Estimator::kCritic;
  o.alpha = alpha;
  o.truncate = truncate;
  o.critic.step = 0.3;
  o.critic.rate_ratio = 0.1;
  o.critic.lambda = critic_lambda;
  o.actor_lambda = actor_lambda;
  return o;
}

/// `o` with the RMSProp actor step of decay `decay`; ε 0.01 keeps the dense reference's
/// finite-difference eligibility errors (~1e-10) from being amplified by 1 / ε.
LearnerOptions with_rms(LearnerOptions o, double decay, RmsMoment moment = RmsMoment::kPlain) {
  o.actor_rms = decay;
  o.actor_rms_eps = 0.01;
  o.actor_rms_moment = moment;
  return o;
}

/// `o` with the actor step size decaying as α / (1 + t / τ), τ = `tau` (--alpha-decay).
LearnerOptions with_decay(LearnerOptions o, double tau) {
  o.alpha_decay = tau;
  return o;
}

/// `o` whose actor trace takes another policy's steps times `scale` (--other-policy-scale).
LearnerOptions with_other_scale(LearnerOptions o, double scale) {
  o.other_policy_scale = scale;
  return o;
}

/// `o` whose actor steps at another policy's steps are `scale` α_t (--other-step-scale) from
/// stream step `from` on (--other-step-from).
LearnerOptions with_other_step(LearnerOptions o, double scale, double from = 0.0) {
  o.other_step_scale = scale;
  o.other_step_from = from;
  return o;
}

/// `o` with the σ treatment: step size `scale` · α and RMSProp ε `eps` (0: --actor-rms-eps) on
/// the policy's state-independent parameters (--sigma-alpha-scale, --sigma-rms-eps).
LearnerOptions with_sigma(LearnerOptions o, double scale, double eps) {
  o.sigma_alpha_scale = scale;
  o.sigma_rms_eps = eps;
  return o;
}

using test::maze_stream;

/// Feeds the same stream to a Learner and a DenseActorCritic and checks they agree.
void check_against_dense(const Policy& policy, const LearnerOptions& options, std::size_t task,
                         const TransitionBatch& stream, double tolerance, bool exact_eligibility = false) {
  Learner learner(policy, task, stream.num_rewards, options);
  DenseActorCritic dense(policy, options, task);
  dense.exact_eligibility = exact_eligibility;
  for (std::size_t i = 0; i < stream.size(); ++i) {
    learner.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                 stream.behavior_policy[i]);
    dense.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
               stream.behavior_policy[i]);
  }
  CHECK(max_abs_difference(learner.theta(), dense.theta) < tolerance);
  const LearnerState state = learner.state();
  CHECK(max_abs_difference(state.critic.weights, dense.critic.w) < tolerance);
  CHECK(state.critic.reward_rate == Approx(dense.critic.rbar).margin(tolerance));
  CHECK(learner.theta() != policy.initial_params());
}

/// 1500 steps of a made-up stream of two-dimensional continuous actions: `observe(rng, obs)`
/// writes each observation (obs_dim values), `policy` draws the action at the fixed behavior θ'
/// `behavior` (its density is the behavior probability), and the two tasks' rewards are
/// a0 − offset and offset − a0.
template <class Observe>
TransitionBatch sampled_stream(const Policy& policy, const std::vector<double>& behavior, std::uint64_t seed,
                               std::uint32_t obs_dim, double offset, Observe observe) {
  Rng rng(seed);
  TransitionBatch stream;
  stream.observation_dim = obs_dim;
  stream.action_dim = 2;
  stream.num_rewards = 2;
  stream.clear(0);
  std::vector<double> obs(obs_dim);
  for (int t = 0; t < 1500; ++t) {
    observe(rng, obs.data());
    double action[2];
    const double log_p = policy.sample(behavior.data(), obs.data(), rng, action);
    stream.observations.insert(stream.observations.end(), obs.begin(), obs.end());
    stream.actions.insert(stream.actions.end(), action, action + 2);
    stream.behavior_prob.push_back(std::exp(log_p));
    stream.behavior_policy.push_back(kInitialPolicy);
    stream.param_version.push_back(0);
    stream.rewards.push_back(action[0] - offset);
    stream.rewards.push_back(offset - action[0]);
  }
  return stream;
}

}  // namespace

TEST_CASE("DifferentialCritic equals a dense differential TD(lambda) with per-decision weights", "[critic]") {
  for (const double lambda : {0.0, 0.7, 1.0}) {
    INFO("lambda " << lambda);
    CriticOptions options;
    options.step = 0.2;
    options.rate_ratio = 0.5;
    options.lambda = lambda;
    const std::size_t n = 7;
    DifferentialCritic critic(n, options);
    DenseCritic dense(n, options);
    Rng rng(5);
    SparseGradient x, x_next;
    x.reserve(3);
    x_next.reserve(3);
    auto draw = [&](SparseGradient& g) {
      g.count = 0;
      for (std::uint32_t i = 0; i < n; ++i)
        if (rng.uniform() < 0.3 && g.count < 3) g.push(i, rng.normal());
    };
    draw(x);
    for (int t = 0; t < 500; ++t) {
      draw(x_next);
      const double r = rng.uniform() < 0.1 ? 1.0 : 0.0, rho = 1.2 * rng.uniform();
      const std::vector<double> xd = test::dense(x, n), xn = test::dense(x_next, n);
      const double delta = critic.td_error(x, r, x_next);
      REQUIRE(delta == Approx(dense.delta(xd, r, xn)).margin(1e-12));
      critic.update(x, rho, delta);
      dense.update(xd, rho, delta);
      std::swap(x, x_next);
    }
    CHECK(max_abs_difference(critic.state().weights, dense.w) < 1e-12);
    CHECK(critic.reward_rate() == Approx(dense.rbar).margin(1e-12));
    CHECK(dense.rbar != 0.0);
  }
}

TEST_CASE("DifferentialCritic refuses out-of-range options, naming the flag", "[critic]") {
  auto refused = [](CriticOptions o, const char* flag) {
    try {
      DifferentialCritic::validate(o);
    } catch (const InputError& e) {
      return std::string(e.what()).find(flag) != std::string::npos;
    }
    return false;
  };
  CriticOptions o;
  o.step = 0.0;
  CHECK(refused(o, "--critic-step"));
  o.step = 1.5;
  CHECK(refused(o, "--critic-step"));
  o = {};
  o.rate_ratio = -0.1;
  CHECK(refused(o, "--rate-ratio"));
  o = {};
  o.lambda = 1.01;
  CHECK(refused(o, "--critic-lambda"));
  o.lambda = std::nan("");
  CHECK(refused(o, "--critic-lambda"));
  CHECK_NOTHROW(DifferentialCritic::validate(CriticOptions{}));
}

TEST_CASE("Learner's critic estimator equals a dense actor-critic on the maze, off- and on-policy", "[critic]") {
  const std::string text = load_env_config({});
  const MazeLayout layout = MazeLayout::parse(text, "maze");
  const TabularSoftmaxPolicy policy(layout.num_states(), 4);
  const TransitionBatch stream = maze_stream(6000, 31, "switching");
  struct Variant {
    const char* name;
    LearnerOptions options;
  };
  LearnerOptions no_truncation = critic_options(0.005, 0.0, 0.0, 0.0);
  no_truncation.critic.step = 0.05;
  const std::vector<Variant> variants = {
      {"lambda 0, truncate 1", critic_options(0.02, 1.0, 0.0, 0.0)},
      {"lambda 0, no truncation, small steps", no_truncation},
      {"critic and actor traces", critic_options(0.02, 1.0, 0.6, 0.8)},
      {"critic and actor traces, decaying alpha", with_decay(critic_options(0.05, 1.0, 0.6, 0.8), 1000.0)},
      {"critic and actor traces, other policies' steps at 0.3",
       with_other_scale(critic_options(0.02, 1.0, 0.6, 0.8), 0.3)},
      {"critic and actor traces, other policies' steps left out",
       with_other_scale(critic_options(0.02, 1.0, 0.6, 0.8), 0.0)},
      {"critic and actor traces, no step at other policies' steps",
       with_other_step(critic_options(0.02, 1.0, 0.6, 0.8), 0.0)},
      {"critic and actor traces, no step at other policies' steps from step 700",
       with_other_step(critic_options(0.02, 1.0, 0.6, 0.8), 0.0, 700.0)},
  };
  for (const Variant& v : variants)
    for (const LearnerMode mode : {LearnerMode::kOffPolicy, LearnerMode::kOnPolicy})
      for (const std::size_t task : {std::size_t{0}, std::size_t{2}}) {
        INFO(v.name << ", " << to_string(mode) << ", task " << task);
        LearnerOptions options = v.options;
        options.mode = mode;
        check_against_dense(policy, options, task, stream, 1e-6);
      }
  // The RMSProp step (--actor-rms) is close to a sign step: it amplifies the dense reference's
  // finite-difference eligibility errors (~1e-10) more, to ~2e-9 here with ε 0.01 (to ~2e-8 with
  // ε 1e-8), and an exact eligibility brings θ to within 1e-13. See DenseActorCritic::close
  // for the one rounding order that matters.
  const std::vector<Variant> rms_variants = {
      {"RMSProp actor step", with_rms(critic_options(0.02, 1.0, 0.0, 0.0), 0.9)},
      {"RMSProp actor step with traces", with_rms(critic_options(0.01, 1.0, 0.6, 0.8), 0.99)},
      {"weighted RMSProp actor step", with_rms(critic_options(0.02, 1.0, 0.0, 0.0), 0.9, RmsMoment::kWeighted)},
      {"weighted RMSProp actor step with traces",
       with_rms(critic_options(0.01, 1.0, 0.6, 0.8), 0.99, RmsMoment::kWeighted)},
      {"RMSProp actor step with traces and a decaying alpha",
       with_decay(with_rms(critic_options(0.02, 1.0, 0.6, 0.8), 0.99), 1500.0)},
      {"RMSProp actor step with traces, other policies' steps at 0.5",
       with_other_scale(with_rms(critic_options(0.01, 1.0, 0.6, 0.8), 0.99), 0.5)},
      {"RMSProp actor step with traces, steps at other policies' steps at 0.3",
       with_other_step(with_rms(critic_options(0.01, 1.0, 0.6, 0.8), 0.99), 0.3)},
      {"RMSProp actor step with traces, steps at other policies' steps at 0.3 from step 500",
       with_other_step(with_rms(critic_options(0.01, 1.0, 0.6, 0.8), 0.99), 0.3, 500.0)},
  };
  for (const Variant& v : rms_variants)
    for (const LearnerMode mode : {LearnerMode::kOffPolicy, LearnerMode::kOnPolicy})
      for (const std::size_t task : {std::size_t{0}, std::size_t{2}}) {
        INFO(v.name << ", " << to_string(mode) << ", task " << task);
        LearnerOptions options = v.options;
        options.mode = mode;
        check_against_dense(policy, options, task, stream, 1e-6);
        // Without the finite-difference errors only rounding is left.
        check_against_dense(policy, options, task, stream, 1e-12, true);
      }
}

#ifdef CHORUS_HAVE_BULLET
TEST_CASE("Learner's critic estimator equals a dense actor-critic on the Gaussian policy", "[critic][gaussian]") {
  for (const FeatureKind kind : {FeatureKind::kBroad, FeatureKind::kGrid}) {
    INFO(to_string(kind));
    const GaussianPolicy policy(kind);
    // A made-up stream: random observations, actions from a fixed behavior θ', reward = a0 − 0.5.
    const std::vector<double> behavior = test::random_theta(policy.num_params(), 3, 0.5);
    const TransitionBatch stream = sampled_stream(policy, behavior, 4, 3, 0.5, [](Rng& rng, double* obs) {
      obs[0] = rng.uniform();
      obs[1] = rng.uniform();
      obs[2] = rng.uniform() < 0.5 ? 0.0 : 1.0;
    });
    for (const auto& options : {critic_options(0.05, 1.0, 0.0, 0.0), critic_options(0.05, 2.0, 0.5, 0.7),
                                with_rms(critic_options(0.005, 1.0, 0.0, 0.0), 0.99),
                                with_rms(critic_options(0.001, 1.0, 0.8, 0.5), 0.99),
                                with_rms(critic_options(0.001, 1.5, 0.8, 0.5), 0.99, RmsMoment::kWeighted),
                                with_decay(with_rms(critic_options(0.003, 1.0, 0.8, 0.5), 0.99), 300.0),
                                with_sigma(critic_options(0.05, 1.0, 0.0, 0.0), 0.3, 0.0),
                                with_sigma(critic_options(0.05, 2.0, 0.5, 0.7), 0.3, 0.0),
                                with_sigma(with_rms(critic_options(0.005, 1.0, 0.0, 0.0), 0.99), 0.5, 0.05),
                                with_sigma(with_rms(critic_options(0.001, 1.5, 0.8, 0.5), 0.99), 1.0, 0.1),
                                with_sigma(with_decay(with_rms(critic_options(0.003, 1.0, 0.8, 0.5), 0.99), 300.0),
                                           0.25, 0.05),
                                // every step of this stream is another policy's (the fixed θ')
                                with_other_scale(with_rms(critic_options(0.003, 1.0, 0.8, 0.5), 0.99), 0.4),
                                with_other_step(with_rms(critic_options(0.003, 1.0, 0.8, 0.5), 0.99), 0.4),
                                test::with_sigma_lift(with_rms(critic_options(0.003, 1.0, 0.8, 0.5), 0.99), 300.0, 0.5)})
      check_against_dense(policy, options, 0, stream, 1e-6);

    // The σ treatment moves the σ parameters (the tail from state_independent_begin()) and,
    // through them, the rest; without it the tail is where it was (a negative control).
    REQUIRE(policy.state_independent_begin() == policy.sigma_param(0));
    const auto run = [&](const LearnerOptions& options) {
      Learner learner(policy, 0, 2, options);
      for (std::size_t i = 0; i < stream.size(); ++i)
        learner.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                     stream.behavior_policy[i]);
      return learner.theta();
    };
    const LearnerOptions base = with_rms(critic_options(0.001, 1.0, 0.8, 0.5), 0.99);
    const std::vector<double> plain = run(base), scaled = run(with_sigma(base, 0.5, 0.0)),
                              eps = run(with_sigma(base, 1.0, 0.1)), same = run(with_sigma(base, 1.0, 0.0));
    CHECK(same == plain);
    for (const std::vector<double>* other : {&scaled, &eps})
      for (std::size_t d = 0; d < kCrawlerActionDim; ++d)
        CHECK(std::abs((*other)[policy.sigma_param(d)] - plain[policy.sigma_param(d)]) > 1e-4);
  }
}

#endif  // CHORUS_HAVE_BULLET

TEST_CASE("Learner's critic estimator equals a dense actor-critic on the linear-Gaussian policy, sigma treatment included",
          "[critic][linear_gaussian]") {
  // Box(2) observations in [-1, 1]^2, Box(2) actions in [-1, 1] x [0, 2]; rewards a0 and −a0.
  const LinearGaussianPolicy policy(2, 0, ActionBox{{-1.0, 0.0}, {1.0, 2.0}});
  REQUIRE(policy.state_independent_begin() == policy.sigma_param(0));
  const std::vector<double> behavior = test::random_theta(policy.num_params(), 5, 0.5);
  const TransitionBatch stream = sampled_stream(policy, behavior, 6, 2, 0.0, [](Rng& rng, double* obs) {
    obs[0] = 2.0 * rng.uniform() - 1.0;
    obs[1] = 2.0 * rng.uniform() - 1.0;
  });
  const LearnerOptions base = with_rms(critic_options(0.003, 1.0, 0.8, 0.5), 0.99);
  for (const auto& options : {base, with_sigma(base, 0.2, 0.0), with_sigma(base, 1.0, 0.05)})
    for (std::size_t task = 0; task < 2; ++task) check_against_dense(policy, options, task, stream, 1e-6);
}

TEST_CASE("Learner's critic estimator: a gap or a new epoch drops the waiting step and the traces", "[critic]") {
  const std::string text = load_env_config({});
  const MazeLayout layout = MazeLayout::parse(text, "maze");
  const TabularSoftmaxPolicy policy(layout.num_states(), 4);
  const EnvShape shape{"maze", 1, layout.num_states(), 1, 4, {"goal0", "goal1", "goal2", "goal3"},
                        maze_signal_names()};
  const TransitionBatch stream = maze_stream(400, 41, "switching");
  const LearnerOptions options = critic_options(0.02, 1.0, 0.5, 0.5);
  TransitionBatch first, second;
  first.observation_dim = second.observation_dim = 1;
  first.action_dim = second.action_dim = 1;
  first.num_rewards = second.num_rewards = 4;
  first.num_signals = second.num_signals = stream.num_signals;
  first.clear(0);
  append_steps(first, stream, 0, 200);
  second.clear(250);  // steps 200..249 lost
  append_steps(second, stream, 250, 400);

  Learner learner(policy, 0, 4, options);
  REQUIRE(learner.consume(first, shape) == BatchProblem::kOk);
  REQUIRE(learner.consume(second, shape) == BatchProblem::kOk);
  CHECK(learner.counters().gaps == 1);

  DenseActorCritic dense(policy, options, 0);
  for (std::size_t i = 0; i < 400; ++i) {
    if (i >= 200 && i < 250) continue;
    if (i == 250) dense.reset();
    dense.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
               stream.behavior_policy[i]);
  }
  CHECK(max_abs_difference(learner.theta(), dense.theta) < 1e-6);
  CHECK(max_abs_difference(learner.state().critic.weights, dense.critic.w) < 1e-6);

  // Negative control: without the reset the reference differs (the gap did matter).
  DenseActorCritic unreset(policy, options, 0);
  for (std::size_t i = 0; i < 400; ++i)
    if (i < 200 || i >= 250)
      unreset.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                   stream.behavior_policy[i]);
  CHECK(max_abs_difference(learner.state().critic.weights, unreset.critic.w) > 1e-6);
}

TEST_CASE("Learner's critic estimator resumes from a checkpoint bit for bit", "[critic][checkpoint]") {
  const std::string text = load_env_config({});
  const MazeLayout layout = MazeLayout::parse(text, "maze");
  const TabularSoftmaxPolicy policy(layout.num_states(), 4);
  const TransitionBatch stream = maze_stream(3000, 51, "switching");
  for (const LearnerOptions& options : {critic_options(0.02, 1.0, 0.4, 0.6), with_rms(critic_options(0.01, 1.0, 0.4, 0.6), 0.99),
                                        with_decay(with_rms(critic_options(0.02, 1.0, 0.4, 0.6), 0.99), 500.0),
                                        with_other_step(with_rms(critic_options(0.01, 1.0, 0.4, 0.6), 0.99), 0.3)}) {
  INFO(options.describe());
  Learner whole(policy, 1, 4, options), first(policy, 1, 4, options);
  auto feed = [&](Learner& l, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i)
      l.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
             stream.behavior_policy[i]);
  };
  feed(whole, 0, 3000);
  feed(first, 0, 1234);
  const std::string path = (std::filesystem::temp_directory_path() / "chorus-critic-checkpoint.test").string();
  save_checkpoint(path, {"goal1", options.describe(), 7, first.state()});
  const LearnerCheckpoint loaded = load_checkpoint(path);
  std::filesystem::remove(path);
  Learner resumed(policy, 1, 4, options);
  resumed.restore(loaded.state);
  CHECK(loaded.state.have_pending);
  // The waiting step (1233) is another policy's: its step factor must survive the checkpoint.
  if (options.other_step_scale != 1.0) REQUIRE(loaded.state.pending_step_scale == options.other_step_scale);
  feed(resumed, 1234, 3000);
  CHECK(resumed.theta() == whole.theta());
  CHECK(resumed.state().critic.weights == whole.state().critic.weights);
  CHECK(resumed.state().critic.reward_rate == whole.state().critic.reward_rate);
  CHECK(resumed.state().actor_rms == whole.state().actor_rms);
  if (options.actor_rms > 0) CHECK(!resumed.state().actor_rms.empty());

  // A reinforce learner refuses a critic's state, and a critic learner of another size too.
  Learner reinforce(policy, 1, 4, LearnerOptions{});
  CHECK_THROWS_AS(reinforce.restore(loaded.state), InputError);
  const TabularSoftmaxPolicy smaller(3, 4);
  Learner other(smaller, 1, 4, options);
  LearnerState wrong = loaded.state;
  wrong.theta.assign(smaller.num_params(), 0.0);
  wrong.trace.assign(smaller.num_params(), 0.0);
  wrong.averaged_update.assign(smaller.num_params(), 0.0);
  CHECK_THROWS_AS(other.restore(wrong), InputError);
  }
}

TEST_CASE("the per-decision weighted TD error is unbiased for the target policy, and truncation is not",
          "[critic][statistics]") {
  // One state s of the maze with fixed critic values: E_mu[rho delta] must equal E_pi[delta]
  // (delta depends on the action through the successor state and the reward). Monte Carlo
  // over N draws of a ~ mu and s' ~ P(.|s, a), checked within 4 standard errors; truncating
  // rho at 1 where pi/mu reaches 3 must miss by far more than that band (negative control).
  const std::string text = load_env_config({});
  const MazeLayout layout = MazeLayout::parse(text, "maze");
  const TabularMdp mdp = maze_mdp(layout);
  const std::size_t S = mdp.num_states, A = mdp.num_actions, task = 0;
  std::vector<double> v(S);
  Rng rng(77);
  for (double& x : v) x = 50.0 * rng.normal();
  const double rbar = 12.0;
  const std::size_t s = 19;  // goal0's state: one action earns the reward
  const double pi[4] = {0.1, 0.6, 0.2, 0.1}, mu[4] = {0.25, 0.2, 0.25, 0.3};
  auto delta_of = [&](std::size_t a, std::size_t next) {
    return mdp.rewards[(s * A + a) * mdp.num_rewards + task] - rbar + v[next] - v[s];
  };
  double exact = 0.0;
  for (std::size_t a = 0; a < A; ++a)
    for (const auto& o : mdp.outcomes[s * A + a]) exact += pi[a] * o.probability * delta_of(a, o.next_state);

  auto estimate = [&](double cap, double& mean, double& se) {
    const int N = 200000;
    double sum = 0.0, sum_sq = 0.0;
    for (int i = 0; i < N; ++i) {
      double u = rng.uniform(), acc = 0.0;
      std::size_t a = 0;
      while (a + 1 < A && u >= acc + mu[a]) acc += mu[a++];
      const auto& outcomes = mdp.outcomes[s * A + a];
      double w = rng.uniform(), c = 0.0;
      std::size_t k = 0;
      while (k + 1 < outcomes.size() && w >= c + outcomes[k].probability) c += outcomes[k++].probability;
      double rho = pi[a] / mu[a];
      if (cap > 0) rho = std::min(rho, cap);
      const double x = rho * delta_of(a, outcomes[k].next_state);
      sum += x;
      sum_sq += x * x;
    }
    mean = sum / N;
    se = std::sqrt((sum_sq / N - mean * mean) / N);
  };
  double mean = 0.0, se = 0.0;
  estimate(0.0, mean, se);
  INFO("exact " << exact << ", IS mean " << mean << " +- " << se);
  CHECK(std::fabs(mean - exact) < 4 * se);
  double truncated = 0.0, truncated_se = 0.0;
  estimate(1.0, truncated, truncated_se);
  INFO("truncated mean " << truncated << " +- " << truncated_se);
  CHECK(std::fabs(truncated - exact) > 10 * truncated_se);
}

TEST_CASE("the critic's average-reward estimate converges to the target policy's exact rate off-policy",
          "[critic][statistics]") {
  // θ frozen (alpha = 0) at a fixed target π; the behavior is the uniform policy. With
  // untruncated weights r̄ tracks π's average reward of goal0; truncated at 0.3 it does not.
  const std::string text = load_env_config({});
  const MazeLayout layout = MazeLayout::parse(text, "maze");
  const TabularMdp mdp = maze_mdp(layout);
  const TabularSoftmaxPolicy policy(layout.num_states(), 4);
  const std::vector<double> theta = test::random_theta(policy.num_params(), 9, 1.0);
  const double exact = average_reward(mdp, softmax_table(policy, theta.data()), 0);
  const TransitionBatch stream = maze_stream(300000, 61, "fixed");
  auto long_run_rate = [&](double truncate) {
    LearnerOptions options = critic_options(0.0, truncate, 0.0, 0.0);
    options.critic.step = 0.05;
    Learner learner(policy, 0, 4, options);
    learner.set_theta(theta);
    double sum = 0.0;
    for (std::size_t i = 0; i < stream.size(); ++i) {
      learner.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                   stream.behavior_policy[i]);
      if (i >= stream.size() / 2) sum += learner.state().critic.reward_rate;
    }
    return sum / static_cast<double>(stream.size() - stream.size() / 2);
  };
  const double untruncated = long_run_rate(0.0);
  INFO("exact " << exact << ", estimated " << untruncated);
  CHECK(untruncated == Approx(exact).epsilon(0.1));
  const double truncated = long_run_rate(0.3);
  INFO("truncated at 0.3: " << truncated);
  CHECK(std::fabs(truncated - exact) > 0.3 * exact);
}

TEST_CASE("per-task settings: preset, then its task values, then flags, then the task's flags", "[critic][presets]") {
  const Preset preset{"test",
                      "a preset with task values",
                      {{"estimator", "critic"},
                       {"alpha", "0.1"},
                       {"alpha", "0.2", "", "goal1"},
                       {"truncate", "2", "", "goal1"},
                       {"critic-step", "0.4", "crawler", "goal2"}},
                      {}};
  auto resolve = [&](const std::string& env, const std::string& task,
                     std::vector<std::pair<std::string, std::string>> flags, std::vector<TaskSetting> own) {
    return resolve_learner_options(env, preset, flags, task, own);
  };
  CHECK(resolve("maze", "", {}, {}).alpha == 0.1);     // a learner of no task: the common values only
  CHECK(resolve("maze", "goal0", {}, {}).alpha == 0.1);
  CHECK(resolve("maze", "goal1", {}, {}).alpha == 0.2);  // the task's value overrides the common one
  CHECK(resolve("maze", "goal1", {}, {}).truncate == 2.0);
  CHECK(resolve("maze", "goal2", {}, {}).critic.step == 0.3);  // that value is the crawler's only
  CHECK(resolve("crawler", "goal2", {}, {}).critic.step == 0.4);
  CHECK(resolve("crawler/broad", "goal2", {}, {}).critic.step == 0.4);  // a bare name: each of its variants
  CHECK(resolve_learner_options("crawler/grid", "paper", {}).alpha == 0.02);  // the family's default α
  // Flags given for every task override the preset's task values; a task's own flags override both.
  CHECK(resolve("maze", "goal1", {{"alpha", "0.5"}}, {}).alpha == 0.5);
  CHECK(resolve("maze", "goal1", {{"alpha", "0.5"}}, {{"goal1", "alpha", "0.7"}}).alpha == 0.7);
  CHECK(resolve("maze", "goal0", {{"alpha", "0.5"}}, {{"goal1", "alpha", "0.7"}}).alpha == 0.5);
  CHECK(resolve("maze", "goal1", {}, {{"goal1", "alpha", "0.7"}, {"goal1", "alpha", "0.8"}}).alpha == 0.8);
  // The task's flags are checked against the task's estimator, and their ranges like any flag's.
  CHECK_THROWS_WITH(resolve("maze", "goal1", {}, {{"goal1", "step", "plain"}}), Catch::Contains("--step"));
  CHECK_NOTHROW(resolve("maze", "goal0", {}, {{"goal1", "alpha", "-1"}}));  // not goal0's
  CHECK_THROWS_WITH(resolve("maze", "goal1", {}, {{"goal1", "alpha", "-1"}}), Catch::Contains("--alpha -1"));

  const TaskSetting parsed = TaskSetting::parse("forward:alpha-decay=4e4");
  CHECK(parsed.task == "forward");
  CHECK(parsed.name == "alpha-decay");
  CHECK(parsed.value == "4e4");
  CHECK(TaskSetting::parse("a:alpha=1=2").value == "1=2");  // refused later, as a number
  for (const char* bad : {"forward", "forward:alpha", ":alpha=1", "forward:=1", "forward:speed=1", "alpha=1"})
    CHECK_THROWS_WITH(TaskSetting::parse(bad), Catch::Contains(std::string("--task-setting '") + bad + "'"));
  CHECK(tasks_named("maze", "recommended", {{"goal3", "alpha", "1"}, {"goal0", "alpha", "1"}, {"goal3", "truncate", "1"}}) ==
        std::vector<std::string>{"goal3", "goal0"});
}

TEST_CASE("a preset's behavior spread: for its environment, and fields given explicitly keep their values",
          "[critic][presets]") {
  BehaviorSpreadOptions crawler;
  apply_preset_spread(crawler, "crawler/grid", "recommended", {});
  CHECK(crawler.sigma_floor == 0.01);
  CHECK(crawler.explore_share == 0.1);
  CHECK(crawler.widen == 1.0);
  CHECK(crawler.from == 0);
  BehaviorSpreadOptions given;
  given.explore_share = 0.5;
  apply_preset_spread(given, "crawler/grid", "recommended", {"behavior_explore_share"});
  CHECK(given.explore_share == 0.5);
  CHECK(given.sigma_floor == 0.01);
  for (const char* env : {"maze", "python", "crawler/broad", "crawler"}) {  // the grid's values only
    BehaviorSpreadOptions other;
    apply_preset_spread(other, env, "recommended", {});
    CHECK(fields_json(other) == fields_json(BehaviorSpreadOptions{}));
  }
  BehaviorSpreadOptions paper;
  apply_preset_spread(paper, "crawler", "paper", {});
  CHECK(fields_json(paper) == fields_json(BehaviorSpreadOptions{}));
  // Every preset's behavior values name a spread field and apply on every environment.
  for (const Preset& preset : presets())
    for (const char* env : {"maze", "crawler/grid", "crawler/broad", "python"}) {
      BehaviorSpreadOptions spread;
      CHECK_NOTHROW(apply_preset_spread(spread, env, preset.name, {}));
      CHECK_NOTHROW(spread.validate());
    }
  CHECK_THROWS_WITH(apply_preset_spread(paper, "crawler/grid", "best", {}), Catch::Contains("unknown preset 'best'"));
}

TEST_CASE("preset critic is recommended's base: the whole preset up to the twelfth crawler round",
          "[critic][presets]") {
  const LearnerOptions critic = resolve_learner_options("crawler", "critic", {});
  CHECK(critic.estimator == Estimator::kCritic);
  CHECK(critic.alpha == 0.006);
  CHECK(critic.actor_rms == 0.99);
  CHECK(critic.critic.lambda == 0.8);
  CHECK(critic.actor_lambda == 0.5);
  CHECK(critic.sigma_alpha_scale == 1.0);
  for (const char* env : {"maze", "python", "crawler/broad"}) {  // where recommended is critic
    nlohmann::json a = settings_json(resolve_learner_options(env, "critic", {}));
    nlohmann::json b = settings_json(resolve_learner_options(env, "recommended", {}));
    a.erase("preset");
    b.erase("preset");
    CHECK(a == b);
  }
  BehaviorSpreadOptions critic_spread;
  apply_preset_spread(critic_spread, "crawler", "critic", {});
  CHECK(fields_json(critic_spread) == fields_json(BehaviorSpreadOptions{}));
}

TEST_CASE("presets resolve, flags override them, and conflicting or unknown ones are refused", "[critic][presets]") {
  const LearnerOptions paper = resolve_learner_options("maze", "paper", {});
  CHECK(paper.estimator == Estimator::kReinforce);
  CHECK(paper.alpha == 0.01);
  CHECK(paper.describe() == LearnerOptions{}.describe());
  const LearnerOptions recommended = resolve_learner_options("maze", "recommended", {});
  CHECK(recommended.estimator == Estimator::kCritic);
  CHECK(recommended.preset == "recommended");
  CHECK(settings_json(recommended).at("estimator") == "critic");
  CHECK_FALSE(settings_json(recommended).contains("step"));
  CHECK(recommended.actor_rms == 0.0);  // the RMSProp actor step is the crawler's and Python's only
  CHECK(recommended.sigma_alpha_scale == 1.0);
  const LearnerOptions crawler = resolve_learner_options("crawler/grid", "recommended", {});
  CHECK(crawler.estimator == Estimator::kExpected);  // the grid's values come after the common ones
  CHECK(crawler.alpha == 0.006);
  CHECK(crawler.actor_rms == 0.99);
  CHECK(crawler.critic.lambda == 0.35);
  CHECK(crawler.sigma_alpha_scale == 0.05);
  const LearnerOptions python = resolve_learner_options("python", "recommended", {});
  CHECK(python.alpha == 0.006);
  CHECK(python.actor_rms == 0.99);
  CHECK(python.sigma_alpha_scale == 0.2);
  CHECK(resolve_learner_options("crawler", "recommended", {{"actor-rms", "0"}}).actor_rms == 0.0);
  const LearnerOptions overridden = resolve_learner_options("maze", "recommended", {{"alpha", "0.5"}});
  CHECK(overridden.alpha == 0.5);
  auto message = [](const std::string& preset, std::vector<std::pair<std::string, std::string>> flags) {
    try {
      resolve_learner_options("maze", preset, flags);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK(message("best", {}).find("unknown preset 'best'") != std::string::npos);
  CHECK(message("recommended", {{"step", "plain"}}).find("--step") != std::string::npos);
  CHECK(message("paper", {{"critic-step", "0.2"}}).find("--critic-step") != std::string::npos);
  CHECK(message("paper", {{"estimator", "critic"}, {"critic-step", "0.2"}}) == "accepted");
  CHECK(message("recommended", {{"critic-lambda", "2"}}).find("--critic-lambda") != std::string::npos);
  CHECK(message("recommended", {{"alpha", "fast"}}).find("not a number") != std::string::npos);
  CHECK(message("recommended", {{"alpha-decay", "-1"}}).find("--alpha-decay") != std::string::npos);
  CHECK(message("paper", {{"alpha-decay", "1000"}}).find("--alpha-decay") != std::string::npos);
  CHECK(resolve_learner_options("crawler", "recommended", {{"alpha-decay", "20000"}}).alpha_decay == 20000.0);
  // The weighted RMSProp moment needs truncation with (1 − d) c ≤ 1 when the RMSProp step is on.
  CHECK(message("recommended", {{"actor-rms-moment", "weighted"}}) == "accepted");  // unused on the maze
  CHECK(message("recommended", {{"actor-rms", "0.99"}, {"actor-rms-moment", "weighted"}}) == "accepted");
  CHECK(message("recommended", {{"actor-rms", "0.9"}, {"truncate", "20"}, {"actor-rms-moment", "weighted"}})
            .find("(1 - actor-rms) * truncate <= 1") != std::string::npos);
  CHECK(message("recommended", {{"actor-rms", "0.99"}, {"truncate", "0"}, {"actor-rms-moment", "weighted"}})
            .find("truncate") != std::string::npos);
  CHECK(message("recommended", {{"actor-rms-moment", "square"}}).find("expected plain or weighted") !=
        std::string::npos);
  CHECK(message("paper", {{"actor-rms-moment", "plain"}}).find("--actor-rms-moment") != std::string::npos);
  // The σ treatment: a step-size factor in (0, 1] and an ε >= 0, critic only.
  CHECK(message("recommended", {{"sigma-alpha-scale", "0.5"}, {"sigma-rms-eps", "1e-3"}}) == "accepted");
  for (const char* bad : {"0", "1.5", "-1"})
    CHECK(message("recommended", {{"sigma-alpha-scale", bad}}).find("--sigma-alpha-scale") != std::string::npos);
  CHECK(message("recommended", {{"sigma-alpha-scale", "0"}}).find("(0, 1]") != std::string::npos);
  CHECK(message("recommended", {{"sigma-rms-eps", "-1e-3"}}).find("--sigma-rms-eps") != std::string::npos);
  CHECK(message("paper", {{"sigma-alpha-scale", "0.5"}}).find("--sigma-alpha-scale") != std::string::npos);
  CHECK(TabularSoftmaxPolicy(3, 4).state_independent_begin() == 12);  // the maze has no such tail
  // Another policy's steps in the actor's trace: a factor in [0, 1], critic only.
  for (const char* good : {"0", "0.3", "1"})
    CHECK(message("recommended", {{"other-policy-scale", good}}) == "accepted");
  for (const char* bad : {"-0.1", "1.5"})
    CHECK(message("recommended", {{"other-policy-scale", bad}}).find("--other-policy-scale") != std::string::npos);
  CHECK(message("paper", {{"other-policy-scale", "0.5"}}).find("--other-policy-scale") != std::string::npos);
  CHECK(message("recommended", {{"other-step-scale", "0.3"}}) == "accepted");
  CHECK(message("recommended", {{"other-step-scale", "2"}}).find("--other-step-scale") != std::string::npos);
}
