#include "bench_learner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "chorus/actor.hpp"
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

}  // namespace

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
