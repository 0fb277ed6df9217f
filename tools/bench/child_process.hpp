#pragma once
#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "load_average.hpp"

namespace chorus::bench {

/// Thrown by check_interrupted() after SIGINT / SIGTERM reached the benchmark.
class Interrupted : public std::runtime_error {
 public:
  Interrupted() : std::runtime_error("interrupted") {}
};

/// Installs SIGINT and SIGTERM handlers that only set a flag (read by interrupted()).
void install_interrupt_handler();
/// True once SIGINT or SIGTERM arrived.
bool interrupted();
/// Throws Interrupted when interrupted().
void check_interrupted();

/// A child process of the benchmark, in its own process group (a terminal's Ctrl-C reaches
/// only the benchmark, which then stops its children), killed if the benchmark dies
/// (PR_SET_PDEATHSIG), stdout and stderr to a log file. The destructor stops it (SIGINT,
/// then SIGKILL after a grace period) and reaps it, so no exit path leaves one behind.
class ChildProcess {
 public:
  /// Starts `argv` (argv[0] an executable path); output goes to `log_path`. Throws
  /// std::runtime_error when it cannot be started.
  ChildProcess(std::string name, const std::vector<std::string>& argv, std::string log_path);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// Name given at start (used in messages).
  const std::string& name() const { return name_; }
  /// Process id.
  pid_t pid() const { return pid_; }
  /// Exit code once it exited (128 + signal when killed by one), nullopt while running.
  std::optional<int> poll();
  /// Waits up to `timeout_s` seconds for the exit; the exit code, or nullopt on timeout.
  std::optional<int> wait(double timeout_s);
  /// Sends `sig` while it runs.
  void signal(int sig);
  /// Stops it: SIGINT, up to `grace_s` seconds, then SIGKILL; returns the exit code.
  int stop(double grace_s);
  /// CPU time used so far (utime + stime of /proc/PID/stat) in nanoseconds; nullopt once reaped.
  std::optional<std::uint64_t> cpu_ns() const;
  /// The last `bytes` bytes of its log.
  std::string log_tail(std::size_t bytes = 2000) const;

 private:
  std::string name_;
  std::string log_path_;
  pid_t pid_ = -1;
  std::optional<int> code_;
};

}  // namespace chorus::bench
