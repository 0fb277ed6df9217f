#include "chorus/app/child_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace chorus::app {
namespace {

ChildExit decode_status(int status) {
  ChildExit out;
  if (WIFEXITED(status)) out.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) out.signal = WTERMSIG(status);
  return out;
}

std::runtime_error system_error(const std::string& what) { return std::runtime_error(what + ": " + std::strerror(errno)); }

/// In the child after fork: own process group, output redirected, default signals, exec.
[[noreturn]] void exec_child(std::vector<char*>& argv, int out_fd, int err_fd, const ChildOptions& options,
                             pid_t parent) {
  ::setpgid(0, 0);
  if (options.die_with_parent) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
  }
  ::dup2(out_fd, STDOUT_FILENO);
  ::dup2(err_fd, STDERR_FILENO);
  ::signal(SIGINT, SIG_DFL);
  ::signal(SIGTERM, SIG_DFL);
  sigset_t none;  // no signal blocked, whatever the parent blocks (run_until_signalled does)
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
  if (options.search_path)
    ::execvp(argv[0], argv.data());
  else
    ::execv(argv[0], argv.data());
  std::fprintf(stderr, "cannot start %s: %s\n", argv[0], std::strerror(errno));
  ::_exit(127);
}

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const ChildOptions& options)
    : log_path_(options.log_path) {
  int out[2] = {-1, -1}, err[2] = {-1, -1};
  if (!log_path_.empty()) {
    out[1] = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (out[1] < 0) throw system_error("cannot create " + log_path_);
    err[1] = out[1];
  } else if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) {
    throw system_error("pipe");
  }
  std::vector<std::string> args = argv;
  std::vector<char*> raw;
  for (std::string& s : args) raw.push_back(s.data());
  raw.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) exec_child(raw, out[1], err[1], options, parent);
  ::close(out[1]);
  if (err[1] != out[1]) ::close(err[1]);
  if (pid < 0) {
    for (int fd : {out[0], err[0]})
      if (fd >= 0) ::close(fd);
    throw system_error("fork");
  }
  pid_ = pid;
  fds_[0] = out[0];
  fds_[1] = err[0];
  pidfd_ = static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !exit_) stop(3.0);
  for (int k = 0; k < 2; ++k) close_output(k);
  if (pidfd_ >= 0) ::close(pidfd_);
}

void ChildProcess::close_output(int k) {
  if (fds_[k] < 0) return;
  ::close(fds_[k]);
  fds_[k] = -1;
}

std::optional<ChildExit> ChildProcess::poll() {
  if (exit_ || pid_ <= 0) return exit_;
  int status = 0;
  if (::waitpid(pid_, &status, WNOHANG) == pid_) exit_ = decode_status(status);
  return exit_;
}

std::optional<ChildExit> ChildProcess::wait(double timeout_s) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  while (!poll()) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return std::nullopt;
    if (pidfd_ >= 0) {
      pollfd ready{pidfd_, POLLIN, 0};
      ::poll(&ready, 1, static_cast<int>(left));  // readable once it exits
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(std::min<long long>(left, 10)));
    }
  }
  return exit_;
}

void ChildProcess::signal(int sig) {
  if (!poll()) ::kill(pid_, sig);
}

ChildExit ChildProcess::stop(double grace_s) {
  signal(SIGINT);
  if (!wait(grace_s)) {
    signal(SIGKILL);
    int status = 0;
    if (::waitpid(pid_, &status, 0) == pid_) exit_ = decode_status(status);
  }
  return exit_.value_or(ChildExit{});
}

std::optional<std::uint64_t> ChildProcess::cpu_ns() const {
  if (exit_) return std::nullopt;
  std::ifstream file("/proc/" + std::to_string(pid_) + "/stat");
  std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  // Fields after "(comm)": state is field 3; utime and stime are fields 14 and 15.
  const std::size_t close = text.rfind(')');
  if (close == std::string::npos) return std::nullopt;
  std::istringstream rest(text.substr(close + 2));
  std::string field;
  std::uint64_t utime = 0, stime = 0;
  for (int index = 3; index <= 15 && rest >> field; ++index) {
    if (index == 14) utime = std::stoull(field);
    if (index == 15) stime = std::stoull(field);
  }
  const long ticks = ::sysconf(_SC_CLK_TCK);
  return (utime + stime) * (1000000000ULL / static_cast<std::uint64_t>(ticks > 0 ? ticks : 100));
}

std::string ChildProcess::log_tail(std::size_t bytes) const {
  if (log_path_.empty()) return "";
  std::ifstream file(log_path_);
  std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  return text.size() > bytes ? text.substr(text.size() - bytes) : text;
}

}  // namespace chorus::app
