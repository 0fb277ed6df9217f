#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace chorus {

/// Thrown for input the user can fix: a malformed file, a bad option value.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Thrown by an environment that cannot go on (a user's Python environment raised, or returned
/// something of the wrong shape): the actor ends its stream cleanly and reports the message.
class EnvironmentFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Shapes of an environment: what a learner needs to know before reading a transition.
struct EnvShape {
  std::string name;                       ///< "maze", "crawler" or "python"
  std::size_t observation_dim = 0;        ///< doubles per observation
  std::size_t num_states = 0;             ///< > 0: observation is a state index in [0, num_states)
  std::size_t action_dim = 0;             ///< doubles per action (1 for a discrete action index)
  std::size_t num_actions = 0;            ///< > 0: discrete actions [0, num_actions); 0: continuous
  std::vector<std::string> reward_names;  ///< one reward channel per task, in task order
  std::vector<std::string> signal_names;  ///< the raw signals of a step, what rewards are made of

  /// True when actions are indices of a finite set (probabilities, not densities).
  bool discrete_actions() const { return num_actions > 0; }
  /// Index of the reward channel called `task`, or -1.
  int task_index(const std::string& task) const {
    for (std::size_t i = 0; i < reward_names.size(); ++i)
      if (reward_names[i] == task) return static_cast<int>(i);
    return -1;
  }
};

/// A continuing (non-episodic) environment with a vector reward, one component per task.
/// It owns its random generator, seeded at construction.
class Environment {
 public:
  virtual ~Environment() = default;
  /// Observation/action shapes and reward channel names.
  virtual const EnvShape& shape() const = 0;
  /// The full configuration as text (for the maze: the maze file), enough to build a copy.
  virtual const std::string& config_text() const = 0;
  /// Current observation, `shape().observation_dim` doubles.
  virtual const double* observation() const = 0;
  /// Performs `action` (`shape().action_dim` doubles) and writes one reward per task.
  virtual void step(const double* action, double* rewards) = 0;
  /// The raw signals of the last step (`shape().signal_names.size()` doubles), from which
  /// every task's reward is computed (chorus/reward_expression.hpp).
  virtual const double* signals() const = 0;
};

}  // namespace chorus
