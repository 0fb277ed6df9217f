#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "chorus/random.hpp"

namespace chorus {

/// Which policy the actor follows at each step (docs/design.md §1, "Behavior schedules").
struct BehaviorSchedule {
  enum class Kind {
    kSwitching,  ///< each known task's latest policy for `switch_every` steps, in turn
    kFixed,      ///< the initial policy (θ = 0) forever: the paper's "random policy"
    kTask,       ///< one task's policy (`task`); the initial policy until it is known
  };
  Kind kind = Kind::kSwitching;
  std::string task;                  ///< for kTask
  std::uint64_t switch_every = 500;  ///< for kSwitching, > 0
  /// For kSwitching, in [0, 1]: the share of slots drawn in proportion to each task's lag
  /// (ScheduleCursor::slot_probabilities); 0 is the plain round robin.
  double lag_weight = 0.0;
  /// What a task's lag is measured by (ScheduleCursor::lag).
  enum class LagSignal {
    kReward,  ///< "reward": relative change of its own-window reward rate between its windows
    kPolicy,  ///< "policy": how far its parameters moved during its own windows (L1 per step)
  };
  LagSignal lag_signal = LagSignal::kReward;

  /// Parses "switching", "fixed" or "task:NAME"; throws InputError otherwise (also for
  /// switch_every 0, lag_weight outside [0, 1] or a lag signal other than "reward" or "policy").
  static BehaviorSchedule parse(const std::string& text, std::uint64_t switch_every = 500, double lag_weight = 0.0,
                                const std::string& lag_signal = "reward");
  /// "reward" or "policy".
  static std::string to_string(LagSignal signal);
  /// The text form accepted by parse().
  std::string to_string() const;
};

/// Runs a BehaviorSchedule over time against a changing set of known tasks.
class ScheduleCursor {
 public:
  /// A cursor over `schedule` for tasks named `task_names` (channel order); `seed` seeds the
  /// slot draws of a lag-weighted schedule (the plain schedules draw nothing).
  ScheduleCursor(BehaviorSchedule schedule, std::vector<std::string> task_names, std::uint64_t seed = 0);

  /// Policy to follow at `step` (task index, or kInitialPolicy = -1), given which tasks
  /// currently have parameters (`known[i]`). Call with non-decreasing steps. For switching, a
  /// slot of switch_every steps goes to the next known task after the previous slot's task
  /// (cyclic, task order); with no known task the initial policy acts.
  /// With lag_weight > 0, a new slot instead goes to a known task not yet measured twice (in
  /// the same cyclic order) or else is drawn from slot_probabilities(known).
  /// The "policy" lag signal reads each task's current parameters: `params[k]` (num_params
  /// doubles, nullptr for an unknown task), at the start and end of task k's windows.
  std::int32_t policy_at(std::uint64_t step, const std::vector<bool>& known, const double* const* params = nullptr,
                         std::size_t num_params = 0);

  /// Records the step just taken under policy_at()'s answer: `rewards` holds every task's
  /// reward; the acting task's own reward adds to its current window.
  void observe(const double* rewards);

  /// Probability of each task (0 for unknown ones) to get the next drawn slot:
  /// (1 − W)/K + W · g_k / Σ g over the K known tasks (uniform where Σ g = 0), W = lag_weight.
  /// The lag g_k is task k's relative learning progress as the actor sees it: the smoothed
  /// |change| of its own-window reward rate between its consecutive windows, over the largest
  /// |rate| it has had.
  std::vector<double> slot_probabilities(const std::vector<bool>& known) const;

  /// Task k's lag g_k (0 until it is measured: two own windows for "reward", one for "policy").
  double lag(std::size_t task) const;

 private:
  /// Reward-rate history of one task's own windows.
  struct TaskWindows {
    std::uint64_t windows = 0;  ///< windows measured
    double last_rate = 0.0;     ///< reward per step of the last window
    double progress = 0.0;      ///< smoothed |rate change| between consecutive windows
    double scale = 0.0;         ///< largest |rate| of a window so far
  };
  std::uint64_t windows_to_measure() const;
  const double* current_params() const;
  void open_window();
  void close_window();
  std::int32_t next_known_after(std::int32_t start, const std::vector<bool>& known, bool unmeasured_only) const;

  BehaviorSchedule schedule_;
  std::int32_t fixed_task_ = -1;
  std::size_t num_tasks_;
  std::int32_t current_ = -1;
  std::uint64_t slot_ = ~std::uint64_t{0};
  Rng rng_;
  std::vector<TaskWindows> history_;
  double window_reward_ = 0.0;
  std::uint64_t window_steps_ = 0;
  const double* const* params_ = nullptr;  ///< policy_at()'s, during the call
  std::size_t num_params_ = 0;
  std::vector<double> window_start_params_;
};

}  // namespace chorus
