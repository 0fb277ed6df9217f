#pragma once
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

#include "chorus/learner.hpp"
#include "chorus/registry.hpp"
#include "chorus/transition.hpp"

namespace chorus::bench {

/// Learner throughput against the straightforward reference update, measured side by side.
struct LearnerBenchResult {
  std::size_t updates = 0;             ///< steps per timed run
  std::size_t params = 0;              ///< length of θ
  double updates_per_s = 0;            ///< chorus::Learner, best of the repeats
  double reference_updates_per_s = 0;  ///< reference loops, best of the repeats
  double max_theta_difference = 0;     ///< |θ_0 − θ_0 reference| after the run (same math)
};

/// Records `steps` transitions of environment `env` under the fixed behavior.
TransitionBatch record_stream(const std::string& env, const std::string& config_text, const Policy& policy,
                              std::size_t steps, std::uint64_t seed);

/// Best updates/s of chorus::Learner (task 0) with `options` over `stream`, `passes` times in
/// a row per run (a run as long as another one it is compared with), of `repeats` runs.
double learner_updates_per_s(const Policy& policy, const TransitionBatch& stream, const LearnerOptions& options,
                             int repeats, std::size_t passes = 1);

/// Times chorus::Learner and the reference update over `stream`, alternating, `repeats` each.
LearnerBenchResult bench_learner(const Policy& policy, const TransitionBatch& stream, const LearnerOptions& options,
                                 int repeats);

/// chorus-bench's "learner" case: the maze (tabular) and, with Bullet, the crawler (Gaussian,
/// grid) learner against the reference loops, each with the paper's estimator and with the
/// critic estimator of the recommended preset, side by side in one run. Prints one line per
/// measurement and returns the figures as JSON fields (learner_*).
nlohmann::json run_learner_cases(std::size_t steps, std::size_t crawler_steps, int repeats);

}  // namespace chorus::bench
