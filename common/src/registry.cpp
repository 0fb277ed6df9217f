#include "chorus/registry.hpp"

namespace chorus {

// One row per environment: a family function in its own file (common/src/env_NAME.cpp).
EnvFamily maze_family();
#ifdef CHORUS_HAVE_BULLET
EnvFamily crawler_family();
#endif
EnvFamily python_family();

const std::vector<EnvFamily>& env_families() {
  static const std::vector<EnvFamily> families{
      maze_family(),
      python_family(),
#ifdef CHORUS_HAVE_BULLET
      crawler_family(),
#endif
  };
  return families;
}

const EnvFamily& env_family(const std::string& env) {
  for (const EnvFamily& family : env_families())
    if (family.name == env) return family;
  throw InputError("unknown environment '" + env + "' (expected one of: " + supported_envs() + ")");
}

double Evaluator::best_possible(std::size_t) const { return std::numeric_limits<double>::quiet_NaN(); }

std::string supported_envs() {
  std::string names;
  for (const EnvFamily& family : env_families()) names += (names.empty() ? "" : ", ") + family.name;
  return names;
}

std::string load_env_config(const EnvOptions& options) { return env_family(options.env).load_config(options); }

std::string preset_scope(const std::string& env, const std::string& config_text) {
  const EnvFamily& family = env_family(env);
  return family.preset_variant ? env + "/" + family.preset_variant(config_text) : env;
}

std::string preset_scope(const EnvOptions& options) {
  return env_family(options.env).preset_variant ? preset_scope(options.env, load_env_config(options)) : options.env;
}

std::unique_ptr<Environment> make_environment(const std::string& env, const std::string& config_text,
                                              std::uint64_t seed) {
  return env_family(env).make_environment(config_text, seed);
}

EnvShape env_shape(const std::string& env, const std::string& config_text) {
  const EnvFamily& family = env_family(env);
  if (family.shape) return family.shape(config_text);
  return family.make_environment(config_text, 0)->shape();
}

std::unique_ptr<Policy> make_policy(const std::string& env, const std::string& config_text) {
  return env_family(env).make_policy(config_text);
}

std::unique_ptr<Evaluator> make_evaluator(const std::string& env, const std::string& config_text,
                                          const Policy& policy, const EvalOptions& options) {
  return env_family(env).make_evaluator(config_text, policy, options);
}

}  // namespace chorus

namespace chorus {

std::vector<TaskExpression> task_expressions(const std::string& env, const std::string& config_text) {
  return env_family(env).task_expressions(config_text);
}

std::unique_ptr<Evaluator> make_reward_evaluator(const std::string& env, const std::string& config_text,
                                                 const Policy& policy, const EvalOptions& options,
                                                 RewardExpression reward) {
  return env_family(env).make_reward_evaluator(config_text, policy, options, std::move(reward));
}

}  // namespace chorus
