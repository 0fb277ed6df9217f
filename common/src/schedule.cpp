#include "chorus/schedule.hpp"

#include <algorithm>
#include <cmath>

#include "chorus/config_fields.hpp"
#include "chorus/demand.hpp"
#include "chorus/environment.hpp"
#include "chorus/transition.hpp"

namespace chorus {

namespace {

/// Smoothing rate of a task's window-to-window progress (the latest change weighs this much).
constexpr double kProgressRate = 0.5;
/// Offset of the slot draws' seed from the seed the cursor is given.
constexpr std::uint64_t kSlotSeedOffset = 0x5C4EDu;

}  // namespace

BehaviorSchedule BehaviorSchedule::parse(const std::string& text, std::uint64_t switch_every, double lag_weight,
                                         const std::string& lag_signal) {
  check_range("--switch-every", static_cast<double>(switch_every), 1, kNoMax, RangeEnds::kClosed, "steps");
  check_range("--lag-weight", lag_weight, 0, 1);
  BehaviorSchedule schedule;
  schedule.switch_every = switch_every;
  schedule.lag_weight = lag_weight;
  if (lag_signal == "reward") {
    schedule.lag_signal = LagSignal::kReward;
  } else if (lag_signal == "policy") {
    schedule.lag_signal = LagSignal::kPolicy;
  } else {
    throw InputError("--lag-signal '" + lag_signal + "' is not a lag signal (expected reward or policy)");
  }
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

std::string BehaviorSchedule::to_string(LagSignal signal) {
  return signal == LagSignal::kPolicy ? "policy" : "reward";
}

std::string BehaviorSchedule::to_string() const {
  switch (kind) {
    case Kind::kSwitching: return "switching";
    case Kind::kFixed: return "fixed";
    case Kind::kTask: return "task:" + task;
  }
  return "?";
}

ScheduleCursor::ScheduleCursor(BehaviorSchedule schedule, std::vector<std::string> task_names, std::uint64_t seed)
    : schedule_(std::move(schedule)),
      num_tasks_(task_names.size()),
      rng_(mix_seed(seed + kSlotSeedOffset)),
      history_(task_names.size()) {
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

std::int32_t ScheduleCursor::next_known_after(std::int32_t start, const std::vector<bool>& known,
                                              bool unmeasured_only) const {
  for (std::size_t offset = 1; offset <= num_tasks_; ++offset) {
    const std::size_t candidate = (static_cast<std::size_t>(start + static_cast<std::int32_t>(num_tasks_)) + offset) %
                                  num_tasks_;
    if (known[candidate] && (!unmeasured_only || history_[candidate].windows < windows_to_measure()))
      return static_cast<std::int32_t>(candidate);
  }
  return kInitialPolicy;
}

std::uint64_t ScheduleCursor::windows_to_measure() const {
  return schedule_.lag_signal == BehaviorSchedule::LagSignal::kPolicy ? 1 : 2;
}

double ScheduleCursor::lag(std::size_t task) const {
  const TaskWindows& h = history_[task];
  if (h.windows < windows_to_measure()) return 0.0;
  if (schedule_.lag_signal == BehaviorSchedule::LagSignal::kPolicy) return h.progress;
  return h.scale > 0 ? h.progress / h.scale : 0.0;
}

const double* ScheduleCursor::current_params() const {
  if (schedule_.lag_signal != BehaviorSchedule::LagSignal::kPolicy || current_ < 0) return nullptr;
  CHORUS_DEMAND(params_ != nullptr, "the policy lag signal needs policy_at() with the tasks' parameters");
  return params_[static_cast<std::size_t>(current_)];
}

std::vector<double> ScheduleCursor::slot_probabilities(const std::vector<bool>& known) const {
  std::vector<double> p(num_tasks_, 0.0);
  double total_lag = 0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < num_tasks_; ++k)
    if (known[k]) {
      total_lag += lag(k);
      ++count;
    }
  if (count == 0) return p;
  const double w = schedule_.lag_weight;
  for (std::size_t k = 0; k < num_tasks_; ++k)
    if (known[k])
      p[k] = total_lag > 0 ? (1 - w) / static_cast<double>(count) + w * lag(k) / total_lag
                           : 1.0 / static_cast<double>(count);
  return p;
}

void ScheduleCursor::observe(const double* rewards) {
  if (schedule_.lag_weight <= 0 || current_ < 0) return;
  window_reward_ += rewards[static_cast<std::size_t>(current_)];
  ++window_steps_;
}

void ScheduleCursor::close_window() {
  const double* theta = current_params();
  const bool params_gone = schedule_.lag_signal == BehaviorSchedule::LagSignal::kPolicy && theta == nullptr;
  if (current_ >= 0 && window_steps_ > 0 && !params_gone) {
    TaskWindows& h = history_[static_cast<std::size_t>(current_)];
    const double steps = static_cast<double>(window_steps_);
    const double rate = window_reward_ / steps;
    double change = std::fabs(rate - h.last_rate);
    if (schedule_.lag_signal == BehaviorSchedule::LagSignal::kPolicy) {
      change = 0;
      for (std::size_t i = 0; i < num_params_; ++i) change += std::fabs(theta[i] - window_start_params_[i]);
      change /= steps;
    }
    // The first measured change is taken as it is, later ones smoothed.
    if (h.windows + 1 == windows_to_measure()) h.progress = change;
    if (h.windows + 1 > windows_to_measure()) h.progress += kProgressRate * (change - h.progress);
    h.scale = std::max(h.scale, std::fabs(rate));
    h.last_rate = rate;
    ++h.windows;
  }
  window_reward_ = 0;
  window_steps_ = 0;
}

void ScheduleCursor::open_window() {
  const double* theta = current_params();
  if (theta != nullptr) window_start_params_.assign(theta, theta + num_params_);
}

std::int32_t ScheduleCursor::policy_at(std::uint64_t step, const std::vector<bool>& known, const double* const* params,
                                       std::size_t num_params) {
  params_ = params;
  num_params_ = num_params;
  switch (schedule_.kind) {
    case BehaviorSchedule::Kind::kFixed: return kInitialPolicy;
    case BehaviorSchedule::Kind::kTask:
      return known[static_cast<std::size_t>(fixed_task_)] ? fixed_task_ : kInitialPolicy;
    case BehaviorSchedule::Kind::kSwitching: break;
  }
  const std::uint64_t slot = step / schedule_.switch_every;
  const bool current_still_known = current_ >= 0 && known[static_cast<std::size_t>(current_)];
  if (slot == slot_ && current_still_known) return current_;
  // Within a slot whose task left, take the next one but keep the slot's boundaries.
  slot_ = slot;
  if (schedule_.lag_weight <= 0) {
    // Next known task after the current one, cyclically; a new slot always advances.
    current_ = next_known_after(current_, known, false);
    return current_;
  }
  close_window();
  const std::int32_t unmeasured = next_known_after(current_, known, true);
  if (unmeasured != kInitialPolicy) {
    current_ = unmeasured;
    open_window();
    return current_;
  }
  const std::vector<double> p = slot_probabilities(known);
  double u = rng_.uniform();
  current_ = kInitialPolicy;
  for (std::size_t k = 0; k < num_tasks_; ++k) {
    if (p[k] <= 0) continue;
    current_ = static_cast<std::int32_t>(k);  // the last known task takes any rounding remainder
    if (u < p[k]) break;
    u -= p[k];
  }
  open_window();
  return current_;
}

}  // namespace chorus
