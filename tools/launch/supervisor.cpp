// The process supervisor of chorus-launch: starts the launch file's processes (a discovery
// server first), relays their output, forwards stop requests, respawns crashed processes and
// reports every exit.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "chorus/app/support.hpp"
#include "chorus/app/timing.hpp"
#include "console.hpp"
#include "launcher.hpp"
#include "progress.hpp"

namespace chorus {
namespace {

using app::Clock;

std::string resolve_command(const std::string& command) {
  if (command.find('/') != std::string::npos) return command;
  const std::string beside = app::executable_dir() + "/" + command;
  if (::access(beside.c_str(), X_OK) == 0) return beside;
  return command;  // execvp searches PATH
}

/// True when process `pid` has a socket bound to UDP port `port` (/proc/net/udp and udp6 give
/// the sockets of the port, /proc/PID/fd the process's): another program on the port does not count.
bool udp_port_bound_by(pid_t pid, int port) {
  std::set<std::string> inodes;
  for (const char* table : {"/proc/net/udp", "/proc/net/udp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      // sl local_address:PORT rem_address st tx_queue:rx_queue tr:tm->when retrnsmt uid timeout inode
      std::istringstream fields(line);
      std::string slot, local, remote, state, queues, timer, retransmits, uid, timeout, inode;
      if (!(fields >> slot >> local >> remote >> state >> queues >> timer >> retransmits >> uid >> timeout >> inode))
        continue;
      const auto colon = local.rfind(':');
      if (colon != std::string::npos && std::stoi(local.substr(colon + 1), nullptr, 16) == port)
        inodes.insert("socket:[" + inode + "]");
    }
  }
  if (inodes.empty()) return false;
  std::error_code ec;
  for (const auto& fd : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec)) {
    const auto target = std::filesystem::read_symlink(fd.path(), ec);
    if (!ec && inodes.count(target.string())) return true;
  }
  return false;
}

/// One supervised process: its entry, pid, output pipes and respawn state.
struct Child {
  const LaunchProcess* spec = nullptr;
  bool server = false;  ///< the discovery server: started first, stopped last
  pid_t pid = -1;
  int fds[2] = {-1, -1};  // stdout, stderr read ends
  std::string partial[2];
  int respawns = 0;
  bool running = false;
  bool respawn_pending = false;
  Clock::time_point respawn_at;
  int exit_code = -1;
  int term_signal = 0;
};

void spawn(Child& child, Console& console) {
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0 || ::pipe2(err_pipe, O_CLOEXEC) != 0)
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const std::string path = resolve_command(child.spec->command);
  std::vector<std::string> argv_strings{path};
  argv_strings.insert(argv_strings.end(), child.spec->args.begin(), child.spec->args.end());
  std::vector<char*> argv;
  for (std::string& s : argv_strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::setpgid(0, 0);  // signals reach children only through the launcher
    ::dup2(out_pipe[1], STDOUT_FILENO);
    ::dup2(err_pipe[1], STDERR_FILENO);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    sigset_t none;  // a child starts with no signal blocked, whatever the launcher blocks
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::execvp(argv[0], argv.data());
    std::fprintf(stderr, "cannot start %s: %s\n", argv[0], std::strerror(errno));
    ::_exit(127);
  }
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  child.pid = pid;
  child.fds[0] = out_pipe[0];
  child.fds[1] = err_pipe[0];
  child.running = true;
  child.exit_code = -1;
  child.term_signal = 0;
  std::string command_line;
  for (const std::string& s : argv_strings) command_line += (command_line.empty() ? "" : " ") + s;
  console.line(child.spec->name, "started pid " + std::to_string(pid) + ": " + command_line);
}

/// Reads what is available on child.fds[k]; prints complete lines; closes at EOF.
void drain(Child& child, int k, Console& console) {
  char buffer[8192];
  const ssize_t n = ::read(child.fds[k], buffer, sizeof buffer);
  if (n <= 0) {
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) return;
    if (!child.partial[k].empty()) console.line(child.spec->name, child.partial[k]);
    child.partial[k].clear();
    ::close(child.fds[k]);
    child.fds[k] = -1;
    return;
  }
  std::string& pending = child.partial[k];
  pending.append(buffer, static_cast<std::size_t>(n));
  std::size_t start = 0;
  for (std::size_t nl; (nl = pending.find('\n', start)) != std::string::npos; start = nl + 1)
    console.line(child.spec->name, pending.substr(start, nl - start));
  pending.erase(0, start);
}

std::string format_double(double v, const char* fmt) {
  if (!std::isfinite(v)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, fmt, v);
  return text;
}

/// The processes of one launch and the state of their supervision.
class Supervisor {
 public:
  Supervisor(const LaunchFile& file, const LaunchOptions& options, const std::atomic<bool>& stop);
  /// Runs every process to its end; 0 when all exited cleanly, 1 otherwise.
  int run();

 private:
  bool start_discovery_server();
  void start_progress();
  void stop_when_asked();
  void kill_overdue();
  void relay_output();
  void reap();
  void respawn_due();
  bool others_active() const;
  bool stop_server_last();
  int exit_report();

  const LaunchFile& file_;
  const LaunchOptions& options_;
  const std::atomic<bool>& stop_;
  const LaunchProcess server_spec_;
  Console console_;
  std::vector<Child> children_;  ///< the discovery server (if any) first
  std::atomic<bool> progress_done_{false};
  std::thread progress_;
  bool stopping_ = false;
  bool killed_ = false;
  Clock::time_point kill_at_;
  bool server_stopping_ = false;  ///< the discovery server was sent SIGINT (it stops last)
  bool server_killed_ = false;
  Clock::time_point server_kill_at_;
};

std::size_t prefix_width(const LaunchFile& file) {
  std::size_t width = file.has_discovery_server ? file.discovery_server.name.size() : 0;
  for (const LaunchProcess& p : file.processes) width = std::max(width, p.name.size());
  return std::max<std::size_t>(width, 6);
}

Supervisor::Supervisor(const LaunchFile& file, const LaunchOptions& options, const std::atomic<bool>& stop)
    : file_(file),
      options_(options),
      stop_(stop),
      server_spec_(file.has_discovery_server ? file.discovery_server.process() : LaunchProcess{}),
      console_(prefix_width(file)) {
  if (file_.has_discovery_server) {
    children_.emplace_back();
    children_.back().spec = &server_spec_;
    children_.back().server = true;
  }
  for (const LaunchProcess& p : file_.processes) {
    children_.emplace_back();
    children_.back().spec = &p;
  }
}

/// Starts the discovery server and waits until it listens; false (and nothing else is
/// started) when it exits, does not listen within ready_timeout, or a stop is requested.
bool Supervisor::start_discovery_server() {
  const DiscoveryServerEntry& ds = file_.discovery_server;
  // Every process (and the progress table's participant) becomes a client of the server.
  ::setenv("ROS_DISCOVERY_SERVER", ds.environment_value().c_str(), 1);
  console_.line("launch", "discovery server " + ds.name + " (id " + std::to_string(ds.id) + ") on " + ds.locator() +
                              "; every process gets ROS_DISCOVERY_SERVER=" + ds.environment_value());
  Child& server = children_.front();
  spawn(server, console_);
  const auto deadline = Clock::now() + app::seconds(ds.ready_timeout);
  bool listening = false;
  int status = 0;
  while (!listening && server.running && !stop_.load() && Clock::now() < deadline) {
    relay_output();
    if (::waitpid(server.pid, &status, WNOHANG) == server.pid) {
      server.running = false;
      server.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      server.term_signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    }
    listening = server.running && udp_port_bound_by(server.pid, ds.port);
  }
  if (listening) {
    console_.line("launch", "discovery server " + ds.name + " listening on UDP port " + std::to_string(ds.port));
    return true;
  }
  const std::string why = !server.running ? "exited (code " + std::to_string(server.exit_code) +
                                                ") before listening; is fastdds-tools installed and the port free?"
                          : stop_.load()  ? "stop requested"
                                          : "not listening on UDP port " + std::to_string(ds.port) + " after " +
                                               format_double(ds.ready_timeout, "%.0f") + " s";
  console_.line("launch", "discovery server " + ds.name + ": " + why + "; starting nothing else");
  if (server.running) {
    ::kill(server.pid, SIGKILL);
    ::waitpid(server.pid, &status, 0);
  }
  for (int k = 0; k < 2; ++k)
    while (server.fds[k] >= 0) drain(server, k, console_);
  return false;
}

void Supervisor::start_progress() {
  if (options_.progress_period <= 0) return;
  progress_ = std::thread([this] {
    try {
      progress_loop(file_.vars, options_.progress_period, progress_done_, console_);
    } catch (const std::exception& e) {
      console_.line("launch", std::string("progress table off: ") + e.what());
    }
  });
}

void Supervisor::stop_when_asked() {
  if (!stop_.load() || stopping_) return;
  stopping_ = true;
  kill_at_ = Clock::now() + app::seconds(file_.stop_timeout);
  console_.line("launch", "stopping: SIGINT to every process");
  for (Child& child : children_) {
    child.respawn_pending = false;
    if (child.running && !child.server) ::kill(child.pid, SIGINT);
  }
}

void Supervisor::kill_overdue() {
  if (!stopping_ || killed_ || Clock::now() < kill_at_) return;
  killed_ = true;
  for (Child& child : children_)
    if (child.running && !child.server) {
      console_.line("launch", child.spec->name + " did not stop within " + format_double(file_.stop_timeout, "%.0f") +
                                  " s: SIGKILL");
      ::kill(child.pid, SIGKILL);
    }
}

/// Relays what the children wrote (waits up to 100 ms for it).
void Supervisor::relay_output() {
  std::vector<pollfd> fds;
  std::vector<std::pair<std::size_t, int>> owners;
  for (std::size_t i = 0; i < children_.size(); ++i)
    for (int k = 0; k < 2; ++k)
      if (children_[i].fds[k] >= 0) {
        fds.push_back({children_[i].fds[k], POLLIN, 0});
        owners.emplace_back(i, k);
      }
  if (fds.empty()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    return;
  }
  if (::poll(fds.data(), fds.size(), 100) <= 0) return;
  for (std::size_t j = 0; j < fds.size(); ++j)
    if (fds[j].revents & (POLLIN | POLLHUP | POLLERR)) drain(children_[owners[j].first], owners[j].second, console_);
}

/// Collects the exits, and schedules the respawn of crashed processes that ask for it.
void Supervisor::reap() {
  int status = 0;
  for (pid_t pid; (pid = ::waitpid(-1, &status, WNOHANG)) > 0;) {
    for (Child& child : children_) {
      if (child.pid != pid || !child.running) continue;
      child.running = false;
      if (WIFEXITED(status)) {
        child.exit_code = WEXITSTATUS(status);
        console_.line("launch", child.spec->name + " exited with code " + std::to_string(child.exit_code));
      } else if (WIFSIGNALED(status)) {
        child.term_signal = WTERMSIG(status);
        console_.line("launch", child.spec->name + " killed by signal " + std::to_string(child.term_signal) + " (" +
                                    strsignal(child.term_signal) + ")");
      }
      const bool crashed = child.term_signal != 0 || child.exit_code != 0;
      if (crashed && !stopping_ && child.spec->respawn && child.respawns < child.spec->max_respawns) {
        child.respawn_pending = true;
        child.respawn_at = Clock::now() + app::seconds(child.spec->respawn_delay);
      }
    }
  }
}

void Supervisor::respawn_due() {
  for (Child& child : children_)
    if (child.respawn_pending && !stopping_ && Clock::now() >= child.respawn_at && child.fds[0] < 0 &&
        child.fds[1] < 0) {
      child.respawn_pending = false;
      ++child.respawns;
      console_.line("launch", "respawning " + child.spec->name + " (" + std::to_string(child.respawns) + " of " +
                                  std::to_string(child.spec->max_respawns) + ")");
      spawn(child, console_);
    }
}

bool Supervisor::others_active() const {
  for (const Child& child : children_)
    if (!child.server && (child.running || child.respawn_pending || child.fds[0] >= 0 || child.fds[1] >= 0))
      return true;
  return false;
}

/// The discovery server goes last: SIGINT once every other process is done, SIGKILL after
/// stop_timeout. True while it is still active.
bool Supervisor::stop_server_last() {
  if (!file_.has_discovery_server) return false;
  Child& server = children_.front();
  if (server.running && !server_stopping_) {
    server_stopping_ = true;
    server_kill_at_ = Clock::now() + app::seconds(file_.stop_timeout);
    console_.line("launch", "every process is done: SIGINT to the discovery server " + server.spec->name);
    ::kill(server.pid, SIGINT);
  } else if (server.running && !server_killed_ && Clock::now() >= server_kill_at_) {
    server_killed_ = true;
    console_.line("launch", server.spec->name + " did not stop within " + format_double(file_.stop_timeout, "%.0f") +
                                " s: SIGKILL");
    ::kill(server.pid, SIGKILL);
  }
  return server.running || server.fds[0] >= 0 || server.fds[1] >= 0;
}

int Supervisor::exit_report() {
  int code = 0;
  nlohmann::json report = nlohmann::json::array();
  std::string summary = "---- exit report (" + file_.name + ")\n";
  for (const Child& child : children_) {
    const bool ok = (child.term_signal == 0 && child.exit_code == 0) ||
                    (child.server && server_stopping_ && !server_killed_ && child.term_signal == SIGINT);
    if (!ok) code = 1;
    const std::string how = child.term_signal ? "signal " + std::to_string(child.term_signal)
                                              : "exit " + std::to_string(child.exit_code);
    const std::string respawned = child.respawns ? ", respawned " + std::to_string(child.respawns) + "x" : "";
    char line[256];
    std::snprintf(line, sizeof line, "  %-12s %s%s\n", child.spec->name.c_str(), how.c_str(), respawned.c_str());
    summary += line;
    report.push_back({{"name", child.spec->name},
                      {"exit_code", child.exit_code},
                      {"signal", child.term_signal},
                      {"respawns", child.respawns}});
  }
  console_.block(summary);
  if (!options_.report.empty()) std::ofstream(options_.report) << report.dump(2) << '\n';
  return code;
}

int Supervisor::run() {
  if (file_.has_discovery_server && !start_discovery_server()) return 1;
  start_progress();
  console_.line("launch", file_.name + ": starting " + std::to_string(file_.processes.size()) +
                              " processes (domain " + file_.vars.at("domain") + ", out " + file_.vars.at("out") + ")");
  for (Child& child : children_)
    if (!child.server) spawn(child, console_);
  for (;;) {
    stop_when_asked();
    kill_overdue();
    relay_output();
    reap();
    respawn_due();
    if (!others_active() && !stop_server_last()) break;
  }
  progress_done_.store(true);
  if (progress_.joinable()) progress_.join();
  return exit_report();
}

/// --dry-run: the resolved command lines, nothing started.
void print_dry_run(const LaunchFile& file) {
  if (file.has_discovery_server) {
    const LaunchProcess server = file.discovery_server.process();
    std::string line = server.name + ": " + resolve_command(server.command);
    for (const std::string& arg : server.args) line += " " + arg;
    std::printf("%s  (discovery server, first)\nenvironment: ROS_DISCOVERY_SERVER=%s\n", line.c_str(),
                file.discovery_server.environment_value().c_str());
  }
  for (const LaunchProcess& p : file.processes) {
    std::string line = p.name + ": " + resolve_command(p.command);
    for (const std::string& arg : p.args) line += " " + arg;
    std::printf("%s%s\n", line.c_str(), p.respawn ? "  (respawn)" : "");
  }
}

}  // namespace

Launcher::Launcher(LaunchFile file, LaunchOptions options) : file_(std::move(file)), options_(std::move(options)) {}

int Launcher::Run() {
  if (options_.dry_run) {
    print_dry_run(file_);
    return 0;
  }
  Supervisor supervisor(file_, options_, stop_);
  return supervisor.run();
}

}  // namespace chorus
