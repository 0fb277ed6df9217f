#include "chorus/registry.hpp"

#include <fstream>
#include <sstream>

#include "chorus/maze.hpp"
#include "chorus/tabular.hpp"
#ifdef CHORUS_HAVE_BULLET
#include "chorus/crawler_hooks.hpp"
#endif

namespace chorus {
namespace {

[[noreturn]] void unknown_env(const std::string& env) {
  throw InputError("unknown environment '" + env + "' (expected one of: " + supported_envs() + ")");
}

/// Exact maze evaluation: goal events per 1000 steps from the stationary distribution.
class MazeEvaluator final : public Evaluator {
 public:
  MazeEvaluator(MazeLayout layout, const Policy& policy)
      : layout_(std::move(layout)),
        mdp_(maze_mdp(layout_)),
        policy_(dynamic_cast<const TabularSoftmaxPolicy&>(policy)) {}
  const std::string& metric() const override { return metric_; }
  double evaluate(std::size_t task, const double* theta) override {
    return exact_goal_rate(layout_, mdp_, softmax_table(policy_, theta), task);
  }
  double best_possible(std::size_t task) const override { return optimal_goal_rate(layout_, task); }

 private:
  MazeLayout layout_;
  TabularMdp mdp_;
  const TabularSoftmaxPolicy& policy_;
  std::string metric_ = "exact_goal_rate";
};

}  // namespace

double Evaluator::best_possible(std::size_t) const { return std::numeric_limits<double>::quiet_NaN(); }

std::string default_maze_path() { return std::string(CHORUS_SOURCE_DIR) + "/deploy/envs/kimura24.maze"; }

std::string supported_envs() {
#ifdef CHORUS_HAVE_BULLET
  return "maze, crawler";
#else
  return "maze";
#endif
}

std::string load_env_config(const EnvOptions& options) {
  if (options.env == "maze") {
    const std::string path = options.maze_file.empty() ? default_maze_path() : options.maze_file;
    return MazeLayout::load(path).text;
  }
#ifdef CHORUS_HAVE_BULLET
  if (options.env == "crawler") return load_crawler_config(options);
#endif
  unknown_env(options.env);
}

std::unique_ptr<Environment> make_environment(const std::string& env, const std::string& config_text,
                                              std::uint64_t seed) {
  if (env == "maze") return std::make_unique<MazeEnvironment>(MazeLayout::parse(config_text, "maze"), seed);
#ifdef CHORUS_HAVE_BULLET
  if (env == "crawler") return make_crawler_environment(config_text, seed);
#endif
  unknown_env(env);
}

std::unique_ptr<Policy> make_policy(const std::string& env, const std::string& config_text) {
  if (env == "maze") {
    const MazeLayout layout = MazeLayout::parse(config_text, "maze");
    return std::make_unique<TabularSoftmaxPolicy>(layout.num_states(), 4);
  }
#ifdef CHORUS_HAVE_BULLET
  if (env == "crawler") return make_crawler_policy(config_text);
#endif
  unknown_env(env);
}

std::unique_ptr<Evaluator> make_evaluator(const std::string& env, const std::string& config_text,
                                          const Policy& policy, const EvalOptions& options) {
  if (env == "maze") return std::make_unique<MazeEvaluator>(MazeLayout::parse(config_text, "maze"), policy);
#ifdef CHORUS_HAVE_BULLET
  if (env == "crawler") return make_crawler_evaluator(config_text, policy, options);
#else
  (void)options;
#endif
  unknown_env(env);
}

}  // namespace chorus
