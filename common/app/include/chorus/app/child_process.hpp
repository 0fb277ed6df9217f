#pragma once
// One child process of a tool (chorus-launch's supervised processes, chorus-bench's actors
// and learners): fork/exec, wait with a deadline, signals, stop with a grace period, output
// to a log file or to pipes the owner reads.
#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace chorus::app {

/// How a child process is started.
struct ChildOptions {
  /// Non-empty: stdout and stderr go to this file (truncated). Empty: to two pipes whose read
  /// ends output_fd(0) / output_fd(1) the owner reads and closes.
  std::string log_path;
  bool search_path = false;      ///< argv[0] without '/' is looked up on PATH (execvp)
  bool die_with_parent = false;  ///< SIGKILL when the parent dies (PR_SET_PDEATHSIG)
};

/// How a child ended: exit code, or the signal that killed it.
struct ChildExit {
  int code = -1;    ///< exit code; -1 when killed by a signal
  int signal = 0;   ///< the signal that killed it; 0 when it exited
  /// The shell's convention: the exit code, or 128 + the signal.
  int status() const { return signal ? 128 + signal : code; }
};

/// A child process in its own process group (a terminal's Ctrl-C reaches only the parent,
/// which decides), with default SIGINT/SIGTERM handling and no signal blocked (whatever the
/// parent blocks). The destructor stops it (SIGINT, 3 s, then SIGKILL) and reaps it, so no
/// exit path leaves one behind.
class ChildProcess {
 public:
  /// Starts `argv` (argv[0] the executable); throws std::runtime_error when it cannot (the
  /// log file, pipes or fork failed; a failed exec is exit code 127 with the reason on stderr).
  ChildProcess(const std::vector<std::string>& argv, const ChildOptions& options);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// Process id.
  pid_t pid() const { return pid_; }
  /// Read end of the stdout (k = 0) or stderr (k = 1) pipe, -1 with a log file or once closed.
  int output_fd(int k) const { return fds_[k]; }
  /// A descriptor that becomes readable (POLLIN) when it exits, for a poll() loop; -1 where
  /// the kernel has no pidfd_open (then poll() it on a timeout).
  int exit_fd() const { return pidfd_; }
  /// Closes the read end k (the owner read its end of file).
  void close_output(int k);
  /// How it ended once it has (reaped here), nullopt while it runs.
  std::optional<ChildExit> poll();
  /// Waits up to `timeout_s` seconds for the end (woken by it, not polled); nullopt on timeout.
  std::optional<ChildExit> wait(double timeout_s);
  /// Sends `sig` while it runs.
  void signal(int sig);
  /// Stops it: SIGINT, up to `grace_s` seconds, then SIGKILL; returns how it ended.
  ChildExit stop(double grace_s);
  /// CPU time used so far (utime + stime of /proc/PID/stat) in nanoseconds; nullopt once reaped.
  std::optional<std::uint64_t> cpu_ns() const;
  /// The last `bytes` bytes of its log file (empty with pipes).
  std::string log_tail(std::size_t bytes = 2000) const;

 private:
  std::string log_path_;
  pid_t pid_ = -1;
  int pidfd_ = -1;  ///< pidfd_open(pid): readable once it exits; -1 where the kernel lacks it
  int fds_[2] = {-1, -1};
  std::optional<ChildExit> exit_;
};

}  // namespace chorus::app
