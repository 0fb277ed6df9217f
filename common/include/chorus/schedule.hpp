#pragma once
#include <cstdint>
#include <string>
#include <vector>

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

  /// Parses "switching", "fixed" or "task:NAME"; throws InputError otherwise.
  static BehaviorSchedule parse(const std::string& text, std::uint64_t switch_every = 500);
  /// The text form accepted by parse().
  std::string to_string() const;
};

/// Runs a BehaviorSchedule over time against a changing set of known tasks.
class ScheduleCursor {
 public:
  /// A cursor over `schedule` for tasks named `task_names` (channel order).
  ScheduleCursor(BehaviorSchedule schedule, std::vector<std::string> task_names);

  /// Policy to follow at `step` (task index, or kInitialPolicy = -1), given which tasks
  /// currently have parameters (`known[i]`; tasks may be appended between calls). Call with non-decreasing steps. For switching, a
  /// slot of switch_every steps goes to the next known task after the previous slot's task
  /// (cyclic, task order); with no known task the initial policy acts.
  std::int32_t policy_at(std::uint64_t step, const std::vector<bool>& known);

 private:
  BehaviorSchedule schedule_;
  std::int32_t fixed_task_ = -1;
  std::int32_t current_ = -1;
  std::uint64_t slot_ = ~std::uint64_t{0};
};

}  // namespace chorus
