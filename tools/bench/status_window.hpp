#pragma once
#include <cstdint>
#include <utility>
#include <vector>

namespace chorus::bench {

/// One reading of a counter: when it arrived, its value and (for the actor) its CPU time.
struct Point {
  double t = 0;
  std::uint64_t value = 0;
  std::uint64_t cpu_ns = 0;
  double blocked_s = 0;  ///< actor: seconds spent inside write() so far
};

/// The first point at or after `from` and the last at or before `to` (null when fewer than two).
inline std::pair<const Point*, const Point*> window(const std::vector<Point>& points, double from, double to) {
  const Point* first = nullptr;
  const Point* last = nullptr;
  for (const Point& p : points) {
    if (p.t >= from && !first) first = &p;
    if (p.t <= to) last = &p;
  }
  if (!first || !last || last->t <= first->t) return {nullptr, nullptr};
  return {first, last};
}

/// The counter's rate per second over a window of window().
inline double rate(const std::pair<const Point*, const Point*>& w) {
  return static_cast<double>(w.second->value - w.first->value) / (w.second->t - w.first->t);
}

}  // namespace chorus::bench
