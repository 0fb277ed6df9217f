#include "chorus/schedule.hpp"

#include "chorus/config_fields.hpp"
#include "chorus/environment.hpp"
#include "chorus/transition.hpp"

namespace chorus {

BehaviorSchedule BehaviorSchedule::parse(const std::string& text, std::uint64_t switch_every) {
  check_range("--switch-every", static_cast<double>(switch_every), 1, kNoMax, RangeEnds::kClosed, "steps");
  BehaviorSchedule schedule;
  schedule.switch_every = switch_every;
  if (text == "switching") {
    schedule.kind = Kind::kSwitching;
  } else if (text == "fixed") {
    schedule.kind = Kind::kFixed;
  } else if (text.rfind("task:", 0) == 0 && text.size() > 5) {
    schedule.kind = Kind::kTask;
    schedule.task = text.substr(5);
  } else {
    throw InputError("unknown behavior '" + text + "' (expected switching, fixed or task:NAME)");
  }
  return schedule;
}

std::string BehaviorSchedule::to_string() const {
  switch (kind) {
    case Kind::kSwitching: return "switching";
    case Kind::kFixed: return "fixed";
    case Kind::kTask: return "task:" + task;
  }
  return "?";
}

ScheduleCursor::ScheduleCursor(BehaviorSchedule schedule, std::vector<std::string> task_names)
    : schedule_(std::move(schedule)) {
  if (schedule_.kind == BehaviorSchedule::Kind::kTask) {
    for (std::size_t i = 0; i < task_names.size(); ++i)
      if (task_names[i] == schedule_.task) fixed_task_ = static_cast<std::int32_t>(i);
    if (fixed_task_ < 0) {
      std::string names;
      for (const auto& n : task_names) names += (names.empty() ? "" : ", ") + n;
      throw InputError("behavior task '" + schedule_.task + "' is not a task of this environment (expected one of: " +
                       names + ")");
    }
  }
}

std::int32_t ScheduleCursor::policy_at(std::uint64_t step, const std::vector<bool>& known) {
  switch (schedule_.kind) {
    case BehaviorSchedule::Kind::kFixed: return kInitialPolicy;
    case BehaviorSchedule::Kind::kTask:
      return known[static_cast<std::size_t>(fixed_task_)] ? fixed_task_ : kInitialPolicy;
    case BehaviorSchedule::Kind::kSwitching: break;
  }
  const std::uint64_t slot = step / schedule_.switch_every;
  const bool current_still_known = current_ >= 0 && known[static_cast<std::size_t>(current_)];
  if (slot != slot_ || !current_still_known) {
    const std::size_t num_tasks = known.size();  // grows when a task joins at runtime
    // Next known task after the current one, cyclically; a new slot always advances.
    const std::int32_t start = current_;
    std::int32_t chosen = kInitialPolicy;
    for (std::size_t offset = 1; offset <= num_tasks; ++offset) {
      const auto candidate = static_cast<std::int32_t>(
          (static_cast<std::size_t>(start + static_cast<std::int32_t>(num_tasks)) + offset) % num_tasks);
      if (known[static_cast<std::size_t>(candidate)]) {
        chosen = candidate;
        break;
      }
    }
    // Within a slot whose task left, take the next one but keep the slot's boundaries.
    current_ = chosen;
    slot_ = slot;
  }
  return current_;
}

}  // namespace chorus
