#pragma once
// Entry points of the Bullet crawler, implemented in crawler.cpp (only with CHORUS_WITH_BULLET).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "chorus/registry.hpp"
#include "chorus/reward_expression.hpp"

namespace chorus {

/// Crawler configuration text (YAML: features, physical constants) from the options.
std::string load_crawler_config(const EnvOptions& options);
/// A crawler environment from its configuration text.
std::unique_ptr<Environment> make_crawler_environment(const std::string& config_text, std::uint64_t seed);
/// The Gaussian policy with the feature map named in the configuration text.
std::unique_ptr<Policy> make_crawler_policy(const std::string& config_text);
/// Rollout evaluator (metric avg_reward) of crawler policies.
std::unique_ptr<Evaluator> make_crawler_evaluator(const std::string& config_text, const Policy& policy,
                                                  const EvalOptions& options);
/// Rollout evaluator (metric avg_reward) of a reward expression over the crawler's signals.
std::unique_ptr<Evaluator> make_crawler_reward_evaluator(const std::string& config_text, const Policy& policy,
                                                         const EvalOptions& options, RewardExpression reward);
/// The feature map the configuration text names ("broad" or "grid"): its preset variant.
std::string crawler_features(const std::string& config_text);
/// The crawler's built-in tasks as reward expressions (forward, backward).
std::vector<TaskExpression> crawler_config_tasks(const std::string& config_text);

}  // namespace chorus
