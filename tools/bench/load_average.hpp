#pragma once
#include <fstream>
#include <limits>

namespace chorus::bench {

/// The 1-minute load average of /proc/loadavg (what `uptime` shows first); NaN when unreadable.
inline double load_average_1min() {
  std::ifstream file("/proc/loadavg");
  double load = std::numeric_limits<double>::quiet_NaN();
  file >> load;
  return load;
}

}  // namespace chorus::bench
