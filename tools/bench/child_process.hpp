#pragma once
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "chorus/app/child_process.hpp"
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

/// A child process of the benchmark (chorus/app/child_process.hpp): named, in its own process
/// group, killed if the benchmark dies (PR_SET_PDEATHSIG), stdout and stderr to a log file;
/// the destructor stops and reaps it.
class ChildProcess : public app::ChildProcess {
 public:
  /// Starts `argv` (argv[0] an executable path); output goes to `log_path`. Throws
  /// std::runtime_error when it cannot be started.
  ChildProcess(std::string name, const std::vector<std::string>& argv, const std::string& log_path)
      : app::ChildProcess(argv, app::ChildOptions{log_path, false, true}), name_(std::move(name)) {}

  /// Name given at start (used in messages).
  const std::string& name() const { return name_; }
  /// Exit code once it exited (128 + signal when killed by one), nullopt while running.
  std::optional<int> poll() { return status(app::ChildProcess::poll()); }
  /// Waits up to `timeout_s` seconds for the exit; the exit code, or nullopt on timeout.
  std::optional<int> wait(double timeout_s) { return status(app::ChildProcess::wait(timeout_s)); }

 private:
  static std::optional<int> status(const std::optional<app::ChildExit>& exit) {
    return exit ? std::optional<int>(exit->status()) : std::nullopt;
  }
  std::string name_;
};

/// Throws std::runtime_error (with its log tail) when `child` exited, naming `during`.
void require_running(ChildProcess& child, const char* during);

}  // namespace chorus::bench
