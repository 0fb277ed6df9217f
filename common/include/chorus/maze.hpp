#pragma once
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "chorus/environment.hpp"
#include "chorus/random.hpp"
#include "chorus/reward_expression.hpp"
#include "chorus/tabular.hpp"

namespace chorus {

/// Maze actions, in the order of the policy's action index.
enum MazeAction : std::size_t { kNorth = 0, kEast = 1, kSouth = 2, kWest = 3 };

/// A goal event: choosing `action` in `state` gives `reward` to task `task` only.
struct MazeGoal {
  std::size_t task;
  std::size_t state;
  std::size_t action;
};

/// A grid maze with thin walls, parsed from the `.maze` format: an ASCII wall drawing (cells
/// numbered row-major, `|` and `---` walls, `+` corners), then lines `goal TASK STATE DIR`
/// (DIR one of N E S W). `#` starts a comment line after the drawing.
struct MazeLayout {
  std::size_t rows = 0;
  std::size_t cols = 0;
  /// wall[s][a]: moving from s in direction a is blocked.
  std::vector<std::array<bool, 4>> wall;
  std::vector<MazeGoal> goals;   ///< in file order
  std::vector<int> goal_of;      ///< [s * 4 + a]: task of that goal event, or -1
  std::size_t num_tasks = 0;     ///< 1 + largest task number; every task in 0..n-1 has a goal
  std::string text;              ///< the file's text

  /// Number of states (rows * cols).
  std::size_t num_states() const { return rows * cols; }
  /// State reached by moving from `state` with `action` (the same state into a wall).
  std::size_t move(std::size_t state, std::size_t action) const;
  /// Task whose goal is (state, action), or -1.
  int goal_task(std::size_t state, std::size_t action) const;

  /// Parses maze text; `source` names it in errors ("FILE:LINE: what is wrong", InputError).
  static MazeLayout parse(const std::string& text, const std::string& source);
  /// Reads and parses a file; an unreadable file is an InputError too.
  static MazeLayout load(const std::string& path);
};

/// Reward a goal event gives to its task (paper §4.1).
constexpr double kGoalReward = 100.0;

/// The maze's raw signals per step: state, action (0..3 = N E S W), next_state (after the
/// step: the random state a goal event jumps to), goal (task of the goal event that fired, -1
/// for none), wall (1 when the move was blocked by a wall).
const std::vector<std::string>& maze_signal_names();

/// The maze's tasks as reward expressions over maze_signal_names(), from the goal lines:
/// goalK = kGoalReward times "(state, action) is one of task K's goal events".
std::vector<TaskExpression> maze_task_expressions(const MazeLayout& layout);

/// The maze world (paper §4.1): observation = state index, actions N E S W, a goal event
/// gives kGoalReward to its task and 0 to the others, then the agent jumps to a uniformly
/// random state; moving into a wall keeps the state. Tasks are named goal0, goal1, ...
class MazeEnvironment final : public Environment {
 public:
  /// Starts in a uniformly random state drawn from `seed`'s generator.
  MazeEnvironment(MazeLayout layout, std::uint64_t seed);
  const EnvShape& shape() const override { return shape_; }
  const std::string& config_text() const override { return layout_.text; }
  const double* observation() const override { return &observation_; }
  void step(const double* action, double* rewards) override;
  const double* signals() const override { return signals_.data(); }

  /// The layout.
  const MazeLayout& layout() const { return layout_; }
  /// Current state.
  std::size_t state() const { return state_; }

 private:
  MazeLayout layout_;
  EnvShape shape_;
  Rng rng_;
  std::size_t state_ = 0;
  double observation_ = 0.0;
  std::array<double, 5> signals_{};
};

/// The maze as a TabularMdp (goal events jump uniformly; rewards kGoalReward).
TabularMdp maze_mdp(const MazeLayout& layout);

/// The maze MDP with one reward channel: `reward` over the signals of each (state, action,
/// next state), averaged over the next states (the exact expected reward of every (s, a)).
TabularMdp maze_expression_mdp(const MazeLayout& layout, RewardExpression& reward);

/// Exact average goal rate of `task` (goal events per 1000 steps) of a policy with action
/// probabilities `pi`, from the stationary distribution.
double exact_goal_rate(const MazeLayout& layout, const TabularMdp& mdp, const std::vector<double>& pi,
                       std::size_t task);

/// Most goal tasks open_maze_text() makes: one per state, and a state number has 3 digits.
constexpr std::size_t kMaxOpenMazeTasks = 31 * 31;

/// The `.maze` text of an open square maze (outer walls only) with `tasks` goal tasks, for
/// scaling measurements: side max(4, ceil(sqrt(tasks))) cells, task k's one goal event at state k
/// going north. Throws InputError unless 1 <= tasks <= kMaxOpenMazeTasks.
std::string open_maze_text(std::size_t tasks);

/// The highest goal rate of `task` any policy reaches (goals per 1000 steps), from the optimal
/// average reward of the maze MDP. (Not just shortest paths: another task's goal event is a
/// teleport to a random state, which an optimal policy may use as a shortcut.)
double optimal_goal_rate(const MazeLayout& layout, std::size_t task);

}  // namespace chorus
