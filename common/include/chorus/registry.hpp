#pragma once
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "chorus/environment.hpp"
#include "chorus/policy.hpp"
#include "chorus/reward_expression.hpp"

namespace chorus {

/// Where an environment's configuration comes from (command-line level).
struct EnvOptions {
  std::string env = "maze";  ///< "maze" or "crawler"
  std::string maze_file;     ///< maze: path of the .maze file (default: the shipped kimura24)
  std::string features = "broad";  ///< crawler: "broad" or "grid"
  std::string crawler_file;  ///< crawler: optional YAML of physical constants (default: built in)
};

/// Path of the maze the project ships (envs/kimura24.maze in the data directory,
/// chorus/data_dir.hpp); throws InputError naming every place looked when it is missing.
std::string default_maze_path();

/// Names of the environments this build supports.
std::string supported_envs();

/// Reads the configuration text of the environment `options` describes (for the maze the
/// file's text). This text, with the env name, is what EnvSpec carries on the wire.
/// Throws InputError for an unknown env or an unreadable/malformed file.
std::string load_env_config(const EnvOptions& options);

/// Builds environment `env` from its configuration text, seeded with `seed`.
std::unique_ptr<Environment> make_environment(const std::string& env, const std::string& config_text,
                                              std::uint64_t seed);

/// The shapes of environment `env` built from `config_text` (what a learner checks an EnvSpec
/// against); throws InputError for a malformed configuration.
EnvShape env_shape(const std::string& env, const std::string& config_text);

/// Builds the policy family every task of environment `env` uses (shared by actor and
/// learners, so their probabilities agree).
std::unique_ptr<Policy> make_policy(const std::string& env, const std::string& config_text);

/// Scores one task's policy: the learning-curve metric of an environment.
class Evaluator {
 public:
  virtual ~Evaluator() = default;
  /// Metric name as written to curves.csv ("exact_goal_rate", "avg_reward").
  virtual const std::string& metric() const = 0;
  /// One step of the stream the learner consumes (evaluators that estimate from the stream use
  /// it; the default ignores it): observation, action, behavior probability, every reward.
  virtual void observe(const double* /*obs*/, const double* /*action*/, double /*behavior_prob*/,
                       const double* /*rewards*/) {}
  /// True when observe() uses the steps (a learner then feeds it each one; false: it skips the calls).
  virtual bool observes_stream() const { return false; }
  /// Metric of task `task`'s policy with parameters `theta`.
  virtual double evaluate(std::size_t task, const double* theta) = 0;
  /// The best value any policy can reach for `task`, where it is known (NaN otherwise).
  virtual double best_possible(std::size_t task) const;
};

/// Evaluation options (the crawler's rollouts; the maze evaluation is exact).
struct EvalOptions {
  std::uint64_t rollout_steps = 2000;  ///< crawler: steps per evaluation rollout
  std::uint64_t seed = 0;              ///< seed of the evaluation environment copies
};

/// The evaluator of environment `env`; `policy` must outlive it.
std::unique_ptr<Evaluator> make_evaluator(const std::string& env, const std::string& config_text,
                                          const Policy& policy, const EvalOptions& options);

/// The built-in tasks of environment `env` as named reward expressions over its signals, in
/// reward channel order (maze: from the goal lines; crawler: forward, backward).
std::vector<TaskExpression> task_expressions(const std::string& env, const std::string& config_text);

/// The evaluator of a task whose reward is `reward` over `env`'s signals (maze: the exact
/// average reward, metric exact_avg_reward; crawler: rollouts, metric avg_reward); the
/// Evaluator's task argument is ignored. `policy` must outlive it.
std::unique_ptr<Evaluator> make_reward_evaluator(const std::string& env, const std::string& config_text,
                                                 const Policy& policy, const EvalOptions& options,
                                                 RewardExpression reward);

/// One environment family: everything chorus needs to run it (one row of env_families()).
struct EnvFamily {
  std::string name;  ///< the --env value
  /// Reads the configuration text (throws InputError for an unreadable or malformed one).
  std::string (*load_config)(const EnvOptions& options);
  /// Builds the environment from its configuration text.
  std::unique_ptr<Environment> (*make_environment)(const std::string& config_text, std::uint64_t seed);
  /// Builds the policy family of its tasks.
  std::unique_ptr<Policy> (*make_policy)(const std::string& config_text);
  /// Builds the evaluator of its learning curves; `policy` must outlive it.
  std::unique_ptr<Evaluator> (*make_evaluator)(const std::string& config_text, const Policy& policy,
                                               const EvalOptions& options);
  /// Its built-in tasks as named reward expressions over its signals (channel order).
  std::vector<TaskExpression> (*task_expressions)(const std::string& config_text);
  /// Builds the evaluator of a task defined by a reward expression over its signals.
  std::unique_ptr<Evaluator> (*make_reward_evaluator)(const std::string& config_text, const Policy& policy,
                                                      const EvalOptions& options, RewardExpression reward);
  double default_alpha = 0.01;  ///< the learners' policy step size unless --alpha or a preset sets one
  /// The shapes from the configuration text without building an environment (a family whose
  /// environment lives elsewhere, the Python one); null: build one and ask it.
  EnvShape (*shape)(const std::string& config_text) = nullptr;
  /// The variant of the configuration a preset value may be for, after a slash (the crawler's
  /// feature map: "crawler/grid"); null: the family has none.
  std::string (*preset_variant)(const std::string& config_text) = nullptr;
};

/// What a preset's values are chosen by (PresetValue::env): `env`, or "ENV/VARIANT" for a
/// family with variants (EnvFamily::preset_variant of `config_text`: "crawler/grid").
std::string preset_scope(const std::string& env, const std::string& config_text);
/// preset_scope of the configuration `options` name (read only when the family has variants).
std::string preset_scope(const EnvOptions& options);

/// The environments of this build, one row each (common/src/registry.cpp).
const std::vector<EnvFamily>& env_families();
/// The family named `env`; throws InputError naming it and the supported ones otherwise.
const EnvFamily& env_family(const std::string& env);

}  // namespace chorus
