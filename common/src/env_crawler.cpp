// The crawler's row of the environment table (Bullet builds only): the two-link crawling arm.
#include "chorus/crawler_hooks.hpp"

namespace chorus {

/// The crawler's row of env_families().
EnvFamily crawler_family() {
  EnvFamily family{"crawler",        load_crawler_config,         make_crawler_environment,
                   make_crawler_policy, make_crawler_evaluator, crawler_config_tasks,
                   make_crawler_reward_evaluator, 0.02};  // the paper's α
  family.preset_variant = crawler_features;
  return family;
}

}  // namespace chorus
