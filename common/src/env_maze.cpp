// The maze's row of the environment table: the paper's grid maze with goal events.
#include "chorus/data_dir.hpp"
#include "chorus/maze.hpp"
#include "chorus/registry.hpp"
#include "chorus/tabular.hpp"

namespace chorus {
namespace {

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

/// Exact evaluation of a reward expression: the average reward per step from the stationary
/// distribution, on the maze MDP whose rewards are the expression's expected value per (s, a).
class MazeRewardEvaluator final : public Evaluator {
 public:
  MazeRewardEvaluator(const MazeLayout& layout, const Policy& policy, RewardExpression reward)
      : mdp_(maze_expression_mdp(layout, reward)),
        policy_(dynamic_cast<const TabularSoftmaxPolicy&>(policy)),
        best_(optimal_average_reward(mdp_, 0)) {}
  const std::string& metric() const override { return metric_; }
  double evaluate(std::size_t, const double* theta) override {
    return restart_average_reward(mdp_, softmax_table(policy_, theta), 0, kRestart);
  }
  double best_possible(std::size_t) const override { return best_; }

 private:
  TabularMdp mdp_;
  const TabularSoftmaxPolicy& policy_;
  double best_;
  std::string metric_ = "exact_avg_reward";
  static constexpr double kRestart = 1e-9;
};

std::string load_maze_config(const EnvOptions& options) {
  return MazeLayout::load(options.maze_file.empty() ? default_maze_path() : options.maze_file).text;
}

std::unique_ptr<Environment> make_maze_environment(const std::string& config_text, std::uint64_t seed) {
  return std::make_unique<MazeEnvironment>(MazeLayout::parse(config_text, "maze"), seed);
}

std::unique_ptr<Policy> make_maze_policy(const std::string& config_text) {
  const MazeLayout layout = MazeLayout::parse(config_text, "maze");
  return std::make_unique<TabularSoftmaxPolicy>(layout.num_states(), 4);
}

std::unique_ptr<Evaluator> make_maze_evaluator(const std::string& config_text, const Policy& policy,
                                               const EvalOptions&) {
  return std::make_unique<MazeEvaluator>(MazeLayout::parse(config_text, "maze"), policy);
}

std::unique_ptr<Evaluator> make_maze_reward_evaluator(const std::string& config_text, const Policy& policy,
                                                      const EvalOptions&, RewardExpression reward) {
  return std::make_unique<MazeRewardEvaluator>(MazeLayout::parse(config_text, "maze"), policy, std::move(reward));
}

std::vector<TaskExpression> maze_config_tasks(const std::string& config_text) {
  return maze_task_expressions(MazeLayout::parse(config_text, "maze"));
}

}  // namespace

std::string default_maze_path() { return data_file("envs/kimura24.maze"); }

/// The maze's row of env_families().
EnvFamily maze_family() {
  return {"maze",           load_maze_config,  make_maze_environment, make_maze_policy, make_maze_evaluator,
          maze_config_tasks, make_maze_reward_evaluator, 0.01};  // the paper's α
}

}  // namespace chorus
