#pragma once
// Timing of the services' and tools' loops: one clock, elapsed seconds, periodic deadlines.
#include <chrono>

namespace chorus::app {

/// Steady clock of every loop and deadline.
using Clock = std::chrono::steady_clock;

/// Seconds elapsed since `start`.
inline double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// `seconds` as a clock duration.
inline Clock::duration seconds(double seconds) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

/// Time from now until `deadline`, in whole milliseconds rounded up (0 once it has passed):
/// the timeout of a wait that must wake by the deadline.
inline std::chrono::milliseconds time_until(Clock::time_point deadline) {
  const auto left = deadline - Clock::now();
  if (left <= Clock::duration::zero()) return std::chrono::milliseconds(0);
  return std::chrono::ceil<std::chrono::milliseconds>(left);
}

/// A deadline that comes back every period (status samples, checkpoints, progress tables):
/// due(now) is true once per period.
class PeriodicDeadline {
 public:
  /// First due at `first`, then every `period_seconds` (> 0).
  PeriodicDeadline(double period_seconds, Clock::time_point first) : period_(seconds(period_seconds)), next_(first) {}

  /// True when the deadline has come at `now`; the next one is then one period later, or one
  /// period after `now` when the loop fell behind by more than a period (missed ones do not
  /// fire in a burst).
  bool due(Clock::time_point now) {
    if (now < next_) return false;
    next_ += period_;
    if (next_ <= now) next_ = now + period_;
    return true;
  }
  /// When it is due next.
  Clock::time_point next() const { return next_; }

 private:
  Clock::duration period_;
  Clock::time_point next_;
};

}  // namespace chorus::app
