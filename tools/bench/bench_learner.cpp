#include "bench_learner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <cstdio>

#include "chorus/actor.hpp"
#include "chorus/learner_settings.hpp"
#include "chorus/random.hpp"

namespace chorus::bench {
namespace {

/// The Figure-1 update written the obvious way: a dense eligibility, then plain loops over θ.
class ReferenceLearner {
 public:
  ReferenceLearner(const Policy& policy, std::size_t task, double gamma, double alpha)
      : policy_(policy), task_(task), gamma_(gamma), alpha_(alpha), theta_(policy.num_params(), 0.0),
        trace_(theta_.size(), 0.0), update_(theta_.size(), 0.0), dense_(theta_.size(), 0.0) {
    sparse_.reserve(policy.max_eligibility_nonzeros());
  }
  void step(const double* obs, const double* action, double behavior_prob, const double* rewards) {
    const double log_p = policy_.log_prob_and_eligibility(theta_.data(), obs, action, sparse_);
    const double rho = std::exp(log_p) / behavior_prob;
    std::fill(dense_.begin(), dense_.end(), 0.0);
    for (std::size_t j = 0; j < sparse_.count; ++j) dense_[sparse_.index[j]] = sparse_.value[j];
    likelihood_ = (1.0 + gamma_ * likelihood_) * rho;
    const double reward = rewards[task_];
    for (std::size_t k = 0; k < theta_.size(); ++k) trace_[k] = likelihood_ * dense_[k] + gamma_ * rho * trace_[k];
    double norm = 0.0;
    for (std::size_t k = 0; k < theta_.size(); ++k) {
      update_[k] = reward * trace_[k] + gamma_ * update_[k];
      norm += std::fabs(update_[k]);
    }
    if (norm > 0.0)
      for (std::size_t k = 0; k < theta_.size(); ++k) theta_[k] += alpha_ * update_[k] / norm;
  }
  const std::vector<double>& theta() const { return theta_; }

 private:
  const Policy& policy_;
  std::size_t task_;
  double gamma_, alpha_;
  double likelihood_ = 0.0;
  std::vector<double> theta_, trace_, update_, dense_;
  SparseGradient sparse_;
};

template <typename Fn>
double best_seconds(int repeats, Fn&& fn) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}

void print_learner(const char* label, const LearnerBenchResult& r) {
  std::printf("learner %s, %zu params: %.2f M updates/s; reference loops %.2f M/s; ratio %.2fx; ", label, r.params,
              r.updates_per_s / 1e6, r.reference_updates_per_s / 1e6, r.updates_per_s / r.reference_updates_per_s);
  if (std::isfinite(r.max_theta_difference))
    std::printf("|theta[0] - reference| = %.2g\n", r.max_theta_difference);
  else
    std::printf("the unguarded reference became non-finite\n");
}

/// One environment's learner figures: paper estimator vs reference, and the critic and expected estimators.
void learner_case(const char* key, const char* label, const Policy& policy, const TransitionBatch& stream,
                  const std::string& env, int repeats, nlohmann::json& out) {
  const LearnerOptions paper = resolve_learner_options(env, "paper", {});
  const LearnerOptions critic = resolve_learner_options(env, "critic", {});
  const LearnerBenchResult r = bench_learner(policy, stream, paper, repeats);
  print_learner(label, r);
  const double critic_rate = learner_updates_per_s(policy, stream, critic, repeats);
  const double paper_rate = learner_updates_per_s(policy, stream, paper, repeats);  // again, beside it
  std::printf("learner %s, critic estimator (preset critic: %s): %.2f M updates/s, %.2fx the paper's "
              "estimator measured beside it (%.2f M/s)\n",
              label, critic.describe().c_str(), critic_rate / 1e6, critic_rate / paper_rate, paper_rate / 1e6);
  const LearnerOptions expected = resolve_learner_options(env, "critic", {{"estimator", "expected"}});
  const double expected_rate = learner_updates_per_s(policy, stream, expected, repeats);
  const double paper_again = learner_updates_per_s(policy, stream, paper, repeats);
  std::printf("learner %s, expected estimator (preset critic with --estimator expected: %s): %.2f M updates/s, "
              "%.2fx the paper's estimator measured beside it (%.2f M/s)\n",
              label, expected.describe().c_str(), expected_rate / 1e6, expected_rate / paper_again, paper_again / 1e6);
  const std::string k = std::string("learner_") + key;
  out[k + "_updates_per_s"] = r.updates_per_s;
  out[k + "_reference_updates_per_s"] = r.reference_updates_per_s;
  out[k + "_reference_ratio"] = r.updates_per_s / r.reference_updates_per_s;
  out[k + "_critic_updates_per_s"] = critic_rate;
  out[k + "_critic_to_paper_ratio"] = critic_rate / paper_rate;
  out[k + "_expected_updates_per_s"] = expected_rate;
  out[k + "_expected_to_paper_ratio"] = expected_rate / paper_again;
}

}  // namespace

double learner_updates_per_s(const Policy& policy, const TransitionBatch& stream, const LearnerOptions& options,
                             int repeats, std::size_t passes) {
  const double seconds = best_seconds(repeats, [&] {
    Learner learner(policy, 0, stream.num_rewards, options);
    for (std::size_t pass = 0; pass < passes; ++pass)
      for (std::size_t i = 0; i < stream.size(); ++i)
        learner.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                     stream.behavior_policy[i]);
  });
  return static_cast<double>(stream.size() * passes) / seconds;
}

nlohmann::json run_learner_cases(std::size_t steps, std::size_t crawler_steps, int repeats) {
  nlohmann::json out = nlohmann::json::object();
  const std::string text = load_env_config({});
  const auto policy = make_policy("maze", text);
  const TransitionBatch stream = record_stream("maze", text, *policy, steps, 1);
  learner_case("maze", "maze (tabular softmax)", *policy, stream, "maze", repeats, out);
#ifdef CHORUS_HAVE_BULLET
  EnvOptions crawler;
  crawler.env = "crawler";
  crawler.features = "grid";
  const std::string crawler_text = load_env_config(crawler);
  const auto gaussian = make_policy("crawler", crawler_text);
  // Physics is slow: record a shorter stream and replay it 50 times.
  const TransitionBatch recorded = record_stream("crawler", crawler_text, *gaussian, crawler_steps, 1);
  TransitionBatch replayed = recorded;
  for (int copy = 1; copy < 50; ++copy) append_steps(replayed, recorded, 0, recorded.size());
  learner_case("crawler", "crawler (Gaussian, grid features)", *gaussian, replayed, "crawler", repeats, out);
#else
  (void)crawler_steps;
#endif
  return out;
}

TransitionBatch record_stream(const std::string& env, const std::string& config_text, const Policy& policy,
                              std::size_t steps, std::uint64_t seed) {
  BehaviorActor actor(make_environment(env, config_text, stream_seed(seed, 0, Stream::kEnvironment)), policy,
                      BehaviorSchedule::parse("fixed"), stream_seed(seed, 0, Stream::kActor));
  TransitionBatch batch;
  actor.begin_batch(batch);
  batch.reserve(steps);
  for (std::size_t i = 0; i < steps; ++i) actor.step(batch);
  return batch;
}

LearnerBenchResult bench_learner(const Policy& policy, const TransitionBatch& stream, const LearnerOptions& options,
                                 int repeats) {
  LearnerBenchResult result;
  result.updates = stream.size();
  result.params = policy.num_params();
  double checksum = 0.0;
  const double fast = best_seconds(repeats, [&] {
    Learner learner(policy, 0, stream.num_rewards, options);
    for (std::size_t i = 0; i < stream.size(); ++i)
      learner.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i),
                   stream.behavior_policy[i]);
    checksum = learner.theta()[0];
  });
  double reference_checksum = 0.0;
  const double slow = best_seconds(repeats, [&] {
    ReferenceLearner learner(policy, 0, options.gamma, options.alpha);
    for (std::size_t i = 0; i < stream.size(); ++i)
      learner.step(stream.observation(i), stream.action(i), stream.behavior_prob[i], stream.reward(i));
    reference_checksum = learner.theta()[0];
  });
  result.updates_per_s = static_cast<double>(stream.size()) / fast;
  result.reference_updates_per_s = static_cast<double>(stream.size()) / slow;
  result.max_theta_difference = std::fabs(checksum - reference_checksum);
  return result;
}

}  // namespace chorus::bench
