// The process supervisor of chorus-launch: starts the launch file's processes (a discovery
// server first), relays their output, forwards stop requests, respawns crashed processes and
// reports every exit.
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "chorus/app/child_process.hpp"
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

/// One supervised process: its entry, process (output pipes), and respawn state.
struct Child {
  const LaunchProcess* spec = nullptr;
  bool server = false;  ///< the discovery server: started first, stopped last
  std::unique_ptr<app::ChildProcess> process;  ///< the latest start
  std::string partial[2];
  int respawns = 0;
  bool running = false;
  bool respawn_pending = false;
  Clock::time_point respawn_at;
  int exit_code = -1;
  int term_signal = 0;

  /// Read end of its stdout (0) or stderr (1) pipe; -1 once closed or before the first start.
  int fd(int k) const { return process ? process->output_fd(k) : -1; }
  /// Signals it while it runs.
  void signal(int sig) const {
    if (running) process->signal(sig);
  }
};

void spawn(Child& child, Console& console) {
  std::vector<std::string> argv{resolve_command(child.spec->command)};
  argv.insert(argv.end(), child.spec->args.begin(), child.spec->args.end());
  app::ChildOptions options;
  options.search_path = true;  // a bare name not beside chorus-launch: PATH
  child.process = std::make_unique<app::ChildProcess>(argv, options);  // own process group: signals come from us
  child.running = true;
  child.exit_code = -1;
  child.term_signal = 0;
  std::string command_line;
  for (const std::string& s : argv) command_line += (command_line.empty() ? "" : " ") + s;
  console.line(child.spec->name, "started pid " + std::to_string(child.process->pid()) + ": " + command_line);
}

/// Reads what is available on child.fd(k); prints complete lines; closes at EOF.
void drain(Child& child, int k, Console& console) {
  char buffer[8192];
  const ssize_t n = ::read(child.fd(k), buffer, sizeof buffer);
  if (n <= 0) {
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) return;
    if (!child.partial[k].empty()) console.line(child.spec->name, child.partial[k]);
    child.partial[k].clear();
    child.process->close_output(k);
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
  Supervisor(const LaunchFile& file, const LaunchOptions& options, const std::atomic<bool>& stop,
             const app::WakeFd& wake);
  /// Runs every process to its end; 0 when all exited cleanly, 1 otherwise.
  int run();

 private:
  bool start_discovery_server();
  void start_progress();
  void stop_when_asked();
  void kill_overdue();
  void relay_output();
  int wait_ms() const;
  void reap();
  void respawn_due();
  bool others_active() const;
  bool stop_server_last();
  int exit_report();

  const LaunchFile& file_;
  const LaunchOptions& options_;
  const std::atomic<bool>& stop_;
  const app::WakeFd& wake_;  ///< readable after Stop()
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
  bool started_ = false;  ///< every process was started (the discovery server's wait is over)
};

std::size_t prefix_width(const LaunchFile& file) {
  std::size_t width = file.has_discovery_server ? file.discovery_server.name.size() : 0;
  for (const LaunchProcess& p : file.processes) width = std::max(width, p.name.size());
  return std::max<std::size_t>(width, 6);
}

Supervisor::Supervisor(const LaunchFile& file, const LaunchOptions& options, const std::atomic<bool>& stop,
                       const app::WakeFd& wake)
    : file_(file),
      options_(options),
      stop_(stop),
      wake_(wake),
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
  while (!listening && server.running && !stop_.load() && Clock::now() < deadline) {
    relay_output();
    if (const auto exit = server.process->poll()) {
      server.running = false;
      server.exit_code = exit->code;
      server.term_signal = exit->signal;
    }
    listening = server.running && udp_port_bound_by(server.process->pid(), ds.port);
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
  if (server.running) server.process->stop(0.0);  // SIGKILL at once
  for (int k = 0; k < 2; ++k)
    while (server.fd(k) >= 0) drain(server, k, console_);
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
    if (!child.server) child.signal(SIGINT);
  }
}

void Supervisor::kill_overdue() {
  if (!stopping_ || killed_ || Clock::now() < kill_at_) return;
  killed_ = true;
  for (Child& child : children_)
    if (child.running && !child.server) {
      console_.line("launch", child.spec->name + " did not stop within " + format_double(file_.stop_timeout, "%.0f") +
                                  " s: SIGKILL");
      child.signal(SIGKILL);
    }
}

/// Relays what the children wrote. Waits for output, an exit, Stop() or the next deadline
/// (a SIGKILL or respawn due), 100 ms at most while the discovery server is being started.
void Supervisor::relay_output() {
  std::vector<pollfd> fds;
  std::vector<std::pair<std::size_t, int>> owners;  // (child, 0 stdout / 1 stderr / 2 exit / 3 Stop())
  auto watch = [&](int fd, std::size_t child, int what) {
    if (fd < 0) return;
    fds.push_back({fd, POLLIN, 0});
    owners.emplace_back(child, what);
  };
  for (std::size_t i = 0; i < children_.size(); ++i) {
    for (int k = 0; k < 2; ++k) watch(children_[i].fd(k), i, k);
    if (children_[i].running) watch(children_[i].process->exit_fd(), i, 2);
  }
  watch(wake_.fd(), 0, 3);
  if (::poll(fds.data(), fds.size(), wait_ms()) <= 0) return;
  for (std::size_t j = 0; j < fds.size(); ++j) {
    if (!(fds[j].revents & (POLLIN | POLLHUP | POLLERR))) continue;
    if (owners[j].second < 2) drain(children_[owners[j].first], owners[j].second, console_);
    if (owners[j].second == 3) wake_.clear();  // stop_ is read by the loop
  }
}

/// Milliseconds until the next deadline of the loop (-1: none, wait for an event).
int Supervisor::wait_ms() const {
  std::optional<Clock::time_point> next;
  auto consider = [&next](bool pending, Clock::time_point at) {
    if (pending && (!next || at < *next)) next = at;
  };
  const bool polling = file_.has_discovery_server && !started_;  // the server's port is polled
  consider(polling, Clock::now() + std::chrono::milliseconds(100));
  consider(stopping_ && !killed_, kill_at_);
  consider(server_stopping_ && !server_killed_, server_kill_at_);
  for (const Child& child : children_) {
    consider(child.respawn_pending, child.respawn_at);
    consider(child.running && child.process->exit_fd() < 0, Clock::now() + std::chrono::milliseconds(100));
  }
  if (!next) return -1;
  return static_cast<int>(app::time_until(*next).count());
}

/// Collects the exits, and schedules the respawn of crashed processes that ask for it.
void Supervisor::reap() {
  for (Child& child : children_) {
    if (!child.running) continue;
    const auto exit = child.process->poll();
    if (!exit) continue;
    child.running = false;
    child.exit_code = exit->code;
    child.term_signal = exit->signal;
    if (exit->signal == 0)
      console_.line("launch", child.spec->name + " exited with code " + std::to_string(child.exit_code));
    else
      console_.line("launch", child.spec->name + " killed by signal " + std::to_string(child.term_signal) + " (" +
                                  strsignal(child.term_signal) + ")");
    const bool crashed = child.term_signal != 0 || child.exit_code != 0;
    if (crashed && !stopping_ && child.spec->respawn && child.respawns < child.spec->max_respawns) {
      child.respawn_pending = true;
      child.respawn_at = Clock::now() + app::seconds(child.spec->respawn_delay);
    }
  }
}

void Supervisor::respawn_due() {
  for (Child& child : children_)
    if (child.respawn_pending && !stopping_ && Clock::now() >= child.respawn_at && child.fd(0) < 0 &&
        child.fd(1) < 0) {
      child.respawn_pending = false;
      ++child.respawns;
      console_.line("launch", "respawning " + child.spec->name + " (" + std::to_string(child.respawns) + " of " +
                                  std::to_string(child.spec->max_respawns) + ")");
      spawn(child, console_);
    }
}

bool Supervisor::others_active() const {
  for (const Child& child : children_)
    if (!child.server && (child.running || child.respawn_pending || child.fd(0) >= 0 || child.fd(1) >= 0))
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
    server.signal(SIGINT);
  } else if (server.running && !server_killed_ && Clock::now() >= server_kill_at_) {
    server_killed_ = true;
    console_.line("launch", server.spec->name + " did not stop within " + format_double(file_.stop_timeout, "%.0f") +
                                " s: SIGKILL");
    server.signal(SIGKILL);
  }
  return server.running || server.fd(0) >= 0 || server.fd(1) >= 0;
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
  started_ = true;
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
  Supervisor supervisor(file_, options_, stop_, wake_);
  return supervisor.run();
}

}  // namespace chorus
