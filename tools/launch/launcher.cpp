#include "launcher.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <set>
#include <thread>

#include "chorus/cli_options.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/environment.hpp"

namespace chorus {
namespace {

using Clock = std::chrono::steady_clock;

std::string self_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : exe.parent_path().string();
}

/// Replaces every ${name} of `text` from `vars`; throws InputError for an unknown name.
std::string substitute(const std::string& text, const std::map<std::string, std::string>& vars,
                       const std::string& where) {
  static const std::regex pattern(R"(\$\{([A-Za-z_][A-Za-z0-9_]*)\})");
  std::string out;
  auto begin = std::sregex_iterator(text.begin(), text.end(), pattern);
  std::size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    const std::string name = (*it)[1];
    const auto found = vars.find(name);
    if (found == vars.end()) throw InputError(where + ": unknown variable ${" + name + "}");
    out += text.substr(last, static_cast<std::size_t>(it->position()) - last) + found->second;
    last = static_cast<std::size_t>(it->position() + it->length());
  }
  return out + text.substr(last);
}

std::string resolve_command(const std::string& command) {
  if (command.find('/') != std::string::npos) return command;
  const std::string beside = self_dir() + "/" + command;
  if (::access(beside.c_str(), X_OK) == 0) return beside;
  return command;  // execvp searches PATH
}

/// Output lines of every child go through here, prefixed, never interleaved mid-line.
class Console {
 public:
  explicit Console(std::size_t width) : width_(width) {}
  void line(const std::string& who, const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::fprintf(stdout, "[%-*s] %s\n", static_cast<int>(width_), who.c_str(), text.c_str());
    std::fflush(stdout);
  }
  void block(const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::fputs(text.c_str(), stdout);
    std::fflush(stdout);
  }

 private:
  std::mutex mutex_;
  std::size_t width_;
};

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

/// Prints a table of the actors' and learners' status topics every `period` seconds.
void progress_loop(const std::map<std::string, std::string>& vars, double period, const std::atomic<bool>& done,
                   Console& console) {
  dds::ParticipantConfig config;
  config.domain = std::stoi(vars.at("domain"));
  config.profiles_file = vars.at("profiles");
  config.name = "chorus-launch";
  dds::Participant participant(config);
  auto learner_reader = participant.learner_status_reader(nullptr);
  auto actor_reader = participant.actor_status_reader(nullptr);
  auto spec_reader = participant.env_spec_reader(nullptr);
  std::map<std::uint64_t, std::vector<std::string>> task_names;  // per actor
  std::map<std::string, dds::LearnerStatusMsg> learners;
  std::map<std::uint64_t, dds::ActorStatusMsg> actors;
  auto next = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
  while (!done.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    dds::LearnerStatusMsg l;
    dds::ActorStatusMsg a;
    dds::SampleMeta meta;
    while (learner_reader->take(l, &meta))
      if (meta.valid_data) learners[l.task] = l;
    while (actor_reader->take(a, &meta))
      if (meta.valid_data) actors[a.actor_id] = a;
    dds::EnvSpecMsg spec;
    while (spec_reader->take(spec, &meta))
      if (meta.valid_data) task_names[spec.actor_id] = spec.shape.reward_names;
    if (Clock::now() < next) continue;
    next += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
    std::string table = "---- progress\n";
    for (const auto& [id, s] : actors) {
      const auto& names = task_names[id];
      const std::string behavior = s.current_policy < 0 ? "initial"
                                   : static_cast<std::size_t>(s.current_policy) < names.size()
                                       ? names[static_cast<std::size_t>(s.current_policy)]
                                       : std::to_string(s.current_policy);
      char line[256];
      std::snprintf(line, sizeof line,
                    "  actor %016llx  step %llu  %s steps/s  behavior %s  tasks %zu  learners %u%s\n",
                    static_cast<unsigned long long>(id), static_cast<unsigned long long>(s.steps),
                    format_double(s.steps_per_second, "%.0f").c_str(), behavior.c_str(), s.known_tasks.size(),
                    s.matched_learners, s.finished ? "  (finished)" : "");
      table += line;
    }
    if (!learners.empty()) {
      char head[256];
      std::snprintf(head, sizeof head, "  %-10s %10s %10s %16s %9s %9s %8s %7s %6s %9s %6s\n", "task", "step",
                    "steps/s", learners.begin()->second.metric.c_str(), "rho_mean", "rho_max", "ess", "resets", "gaps",
                    "missed", "ver");
      table += head;
    }
    for (const auto& [task, s] : learners) {
      char line[256];
      std::snprintf(line, sizeof line, "  %-10s %10llu %10s %16s %9s %9s %8s %7llu %6llu %9llu %6u%s\n", task.c_str(),
                    static_cast<unsigned long long>(s.next_seq), format_double(s.steps_per_second, "%.0f").c_str(),
                    format_double(s.metric_value, "%.4g").c_str(), format_double(s.mean_rho, "%.3g").c_str(),
                    format_double(s.max_rho, "%.3g").c_str(), format_double(s.effective_sample_size, "%.0f").c_str(),
                    static_cast<unsigned long long>(s.trace_resets), static_cast<unsigned long long>(s.gaps),
                    static_cast<unsigned long long>(s.steps_missed), s.params_version, s.finished ? " done" : "");
      table += line;
    }
    console.block(table);
  }
}

}  // namespace

namespace {

/// "FILE:LINE" of `node` (just FILE when the node has no position).
std::string where_in(const std::string& path, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? path + ":" + std::to_string(mark.line + 1) : path;
}

/// Refuses keys of map `node` outside `allowed`, naming the key, its line and what is allowed.
void check_keys(const YAML::Node& node, const std::vector<std::string>& allowed, const std::string& path,
                const std::string& what) {
  for (const auto& item : node) {
    const std::string key = item.first.IsScalar() ? item.first.Scalar() : "?";
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string list;
    for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw InputError(where_in(path, item.first) + ": unknown key '" + key + "' in " + what + " (expected one of " +
                     list + ")");
  }
}

/// The scalar `node` (value of `key`) as a T; InputError naming file, line, key and value otherwise.
template <class T>
T scalar(const YAML::Node& node, const std::string& path, const std::string& key, const char* expected) {
  if (!node.IsScalar())
    throw InputError(where_in(path, node) + ": " + key + " must be " + expected + ", not a list or map");
  try {
    return node.as<T>();
  } catch (const YAML::BadConversion&) {
    throw InputError(where_in(path, node) + ": " + key + ": '" + node.Scalar() + "' is not " + expected);
  }
}

const std::vector<std::string> kFileKeys = {"name", "vars", "stop_timeout", "processes", "discovery_server"};
const std::vector<std::string> kProcessKeys = {"name", "command", "args", "respawn", "max_respawns", "respawn_delay"};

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

/// An integer field of the launch file in [lo, hi]; throws InputError naming `where`.
int parse_int_field(const std::string& text, const std::string& where, int lo, int hi) {
  const std::optional<long> value = parse_whole_integer(text);
  if (!value) throw InputError(where + ": '" + text + "' is not an integer");
  if (*value < lo || *value > hi)
    throw InputError(where + ": " + text + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<int>(*value);
}

const std::vector<std::string> kDiscoveryServerKeys = {"id", "address", "port", "ready_timeout", "command", "name"};

/// The `discovery_server:` entry; every field optional, ${var}s substituted; throws InputError
/// naming the file, line and field.
DiscoveryServerEntry parse_discovery_server(const YAML::Node& node, const std::map<std::string, std::string>& vars,
                                            const std::string& path) {
  if (!node.IsMap())
    throw InputError(where_in(path, node) + ": discovery_server must be a map (keys id, address, port, ...)");
  check_keys(node, kDiscoveryServerKeys, path, "discovery_server");
  DiscoveryServerEntry ds;
  std::string text, where;
  auto field = [&](const char* key) {
    if (!node[key]) return false;
    where = where_in(path, node[key]) + ": discovery_server." + key;
    text = substitute(scalar<std::string>(node[key], path, std::string("discovery_server.") + key, "a value"), vars,
                      where);
    return true;
  };
  if (field("id")) ds.id = parse_int_field(text, where, 0, 255);
  if (field("port")) ds.port = parse_int_field(text, where, 1, 65535);
  if (field("address")) {
    in_addr parsed{};
    if (::inet_pton(AF_INET, text.c_str(), &parsed) != 1)
      throw InputError(where + ": '" + text + "' is not an IPv4 address (e.g. 127.0.0.1 or 10.0.0.5)");
    ds.address = text;
  }
  if (field("ready_timeout")) {
    char* end = nullptr;
    ds.ready_timeout = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !(ds.ready_timeout > 0.0) || !std::isfinite(ds.ready_timeout))
      throw InputError(where + ": '" + text + "' must be a number of seconds > 0");
  }
  if (field("command")) {
    if (text.empty()) throw InputError(where + ": must not be empty");
    ds.command = text;
  }
  if (field("name")) {
    if (text.empty()) throw InputError(where + ": must not be empty");
    ds.name = text;
  }
  return ds;
}

}  // namespace

LaunchProcess DiscoveryServerEntry::process() const {
  LaunchProcess p;
  p.name = name;
  p.command = command;
  p.args = {"-i", std::to_string(id), "-l", address, "-p", std::to_string(port)};
  return p;
}

LaunchFile LaunchFile::load(const std::string& path, const std::map<std::string, std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path + ": cannot read the launch file");
  } catch (const YAML::ParserException& e) {
    throw InputError(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": " + e.what());
  }
  if (!root.IsMap()) throw InputError(path + ": a launch file is a YAML map with a 'processes' list");
  LaunchFile file;
  try {
    check_keys(root, kFileKeys, path, "the launch file");
    file.name = root["name"] ? scalar<std::string>(root["name"], path, "name", "a string")
                             : std::filesystem::path(path).stem().string();
    file.vars["bin"] = self_dir();
    file.vars["source"] = CHORUS_SOURCE_DIR;
    file.vars["name"] = file.name;
    file.vars["domain"] = "0";
    file.vars["profiles"] = dds::default_profiles_file();
    file.vars["out"] = "out/" + file.name;
    if (root["vars"]) {
      if (!root["vars"].IsMap()) throw InputError(where_in(path, root["vars"]) + ": vars must be a map NAME: VALUE");
      for (const auto& item : root["vars"]) {
        const std::string name = scalar<std::string>(item.first, path, "a variable name", "a string");
        file.vars[name] = scalar<std::string>(item.second, path, "vars." + name, "a string");
      }
    }
    for (const auto& [k, v] : overrides) file.vars[k] = v;
    // Variables may refer to each other (e.g. out: ${source}/out): resolve in a few passes.
    for (int pass = 0; pass < 4; ++pass)
      for (auto& [k, v] : file.vars) v = substitute(v, file.vars, path + ": vars." + k);
    if (root["stop_timeout"]) {
      file.stop_timeout = scalar<double>(root["stop_timeout"], path, "stop_timeout", "a number of seconds");
      if (!(file.stop_timeout > 0.0 && std::isfinite(file.stop_timeout)))
        throw InputError(where_in(path, root["stop_timeout"]) + ": stop_timeout must be > 0 seconds");
    }
    if (!root["processes"] || !root["processes"].IsSequence() || root["processes"].size() == 0)
      throw InputError(path + ": 'processes' must be a non-empty list");
    std::set<std::string> names;
    if (root["discovery_server"]) {
      file.discovery_server = parse_discovery_server(root["discovery_server"], file.vars, path);
      file.has_discovery_server = true;
      file.vars["discovery_server"] = file.discovery_server.locator();
      names.insert(file.discovery_server.name);
    }
    for (const auto& node : root["processes"]) {
      const std::string at = where_in(path, node);
      if (!node.IsMap()) throw InputError(at + ": a process is a map with 'name' and 'command'");
      check_keys(node, kProcessKeys, path, "a process");
      if (!node["name"]) throw InputError(at + ": a process without 'name'");
      LaunchProcess p;
      p.name = scalar<std::string>(node["name"], path, "name", "a string");
      if (p.name.empty()) throw InputError(at + ": a process with an empty name");
      if (!names.insert(p.name).second)
        throw InputError(at + ": process name '" + p.name + "' used twice (or by the discovery server)");
      if (!node["command"]) throw InputError(at + ": process '" + p.name + "' has no 'command'");
      const std::string where = path + ": process " + p.name;
      p.command = substitute(scalar<std::string>(node["command"], path, "command", "a string"), file.vars, where);
      if (p.command.empty()) throw InputError(where_in(path, node["command"]) + ": process '" + p.name +
                                              "' has an empty command");
      if (node["args"]) {
        if (!node["args"].IsSequence())
          throw InputError(where_in(path, node["args"]) + ": args of process '" + p.name + "' must be a list");
        for (const auto& arg : node["args"])
          p.args.push_back(substitute(scalar<std::string>(arg, path, "args", "a string"), file.vars, where));
      }
      if (node["respawn"]) p.respawn = scalar<bool>(node["respawn"], path, "respawn", "true or false");
      if (node["max_respawns"])
        p.max_respawns = scalar<int>(node["max_respawns"], path, "max_respawns", "an integer");
      if (node["respawn_delay"])
        p.respawn_delay = scalar<double>(node["respawn_delay"], path, "respawn_delay", "a number of seconds");
      if (p.max_respawns < 0) throw InputError(where + ": max_respawns must be >= 0");
      if (!(p.respawn_delay >= 0.0 && std::isfinite(p.respawn_delay)))
        throw InputError(where + ": respawn_delay must be >= 0 seconds");
      file.processes.push_back(std::move(p));
    }
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": " + e.what());
  }
  return file;
}

Launcher::Launcher(LaunchFile file, LaunchOptions options) : file_(std::move(file)), options_(std::move(options)) {}

int Launcher::Run() {
  const DiscoveryServerEntry& ds = file_.discovery_server;
  const LaunchProcess server_spec = file_.has_discovery_server ? ds.process() : LaunchProcess{};
  if (options_.dry_run) {
    if (file_.has_discovery_server) {
      std::string line = server_spec.name + ": " + resolve_command(server_spec.command);
      for (const std::string& arg : server_spec.args) line += " " + arg;
      std::printf("%s  (discovery server, first)\nenvironment: ROS_DISCOVERY_SERVER=%s\n", line.c_str(),
                  ds.environment_value().c_str());
    }
    for (const LaunchProcess& p : file_.processes) {
      std::string line = p.name + ": " + resolve_command(p.command);
      for (const std::string& arg : p.args) line += " " + arg;
      std::printf("%s%s\n", line.c_str(), p.respawn ? "  (respawn)" : "");
    }
    return 0;
  }
  std::size_t width = file_.has_discovery_server ? server_spec.name.size() : 0;
  for (const LaunchProcess& p : file_.processes) width = std::max(width, p.name.size());
  Console console(std::max<std::size_t>(width, 6));
  std::vector<Child> children;
  if (file_.has_discovery_server) {
    children.emplace_back();
    children.back().spec = &server_spec;
    children.back().server = true;
  }
  for (const LaunchProcess& p : file_.processes) {
    children.emplace_back();
    children.back().spec = &p;
  }

  if (file_.has_discovery_server) {
    // Every process (and the progress table's participant) becomes a client of the server.
    ::setenv("ROS_DISCOVERY_SERVER", ds.environment_value().c_str(), 1);
    console.line("launch", "discovery server " + ds.name + " (id " + std::to_string(ds.id) + ") on " + ds.locator() +
                               "; every process gets ROS_DISCOVERY_SERVER=" + ds.environment_value());
    Child& server = children.front();
    spawn(server, console);
    const auto deadline =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(ds.ready_timeout));
    bool listening = false;
    int status = 0;
    while (!listening && server.running && !stop_.load() && Clock::now() < deadline) {
      std::vector<pollfd> fds;
      for (int k = 0; k < 2; ++k)
        if (server.fds[k] >= 0) fds.push_back({server.fds[k], POLLIN, 0});
      if (!fds.empty() && ::poll(fds.data(), fds.size(), 50) > 0)
        for (int k = 0; k < 2; ++k)
          for (const pollfd& f : fds)
            if (f.fd == server.fds[k] && (f.revents & (POLLIN | POLLHUP | POLLERR))) drain(server, k, console);
      if (fds.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (::waitpid(server.pid, &status, WNOHANG) == server.pid) {
        server.running = false;
        server.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        server.term_signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
      }
      listening = server.running && udp_port_bound_by(server.pid, ds.port);
    }
    if (!listening) {
      const std::string why = !server.running ? "exited (code " + std::to_string(server.exit_code) +
                                                    ") before listening; is fastdds-tools installed and the port free?"
                                              : (stop_.load() ? "stop requested"
                                                              : "not listening on UDP port " + std::to_string(ds.port) +
                                                                    " after " + format_double(ds.ready_timeout, "%.0f") +
                                                                    " s");
      console.line("launch", "discovery server " + ds.name + ": " + why + "; starting nothing else");
      if (server.running) {
        ::kill(server.pid, SIGKILL);
        ::waitpid(server.pid, &status, 0);
      }
      for (int k = 0; k < 2; ++k)
        while (server.fds[k] >= 0) drain(server, k, console);
      return 1;
    }
    console.line("launch", "discovery server " + ds.name + " listening on UDP port " + std::to_string(ds.port));
  }

  std::atomic<bool> progress_done{false};
  std::thread progress;
  if (options_.progress_period > 0)
    progress = std::thread([&] {
      try {
        progress_loop(file_.vars, options_.progress_period, progress_done, console);
      } catch (const std::exception& e) {
        console.line("launch", std::string("progress table off: ") + e.what());
      }
    });

  console.line("launch", file_.name + ": starting " + std::to_string(file_.processes.size()) +
                             " processes (domain " + file_.vars["domain"] + ", out " + file_.vars["out"] + ")");
  for (Child& child : children)
    if (!child.server) spawn(child, console);

  bool stopping = false;
  Clock::time_point kill_at;
  bool killed = false;
  bool server_stopping = false;  // the discovery server was sent SIGINT (it stops last)
  bool server_killed = false;
  Clock::time_point server_kill_at;
  for (;;) {
    if (stop_.load() && !stopping) {
      stopping = true;
      kill_at =
          Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(file_.stop_timeout));
      console.line("launch", "stopping: SIGINT to every process");
      for (Child& child : children) {
        child.respawn_pending = false;
        if (child.running && !child.server) ::kill(child.pid, SIGINT);
      }
    }
    if (stopping && !killed && Clock::now() >= kill_at) {
      killed = true;
      for (Child& child : children)
        if (child.running && !child.server) {
          console.line("launch", child.spec->name + " did not stop within " +
                                     format_double(file_.stop_timeout, "%.0f") + " s: SIGKILL");
          ::kill(child.pid, SIGKILL);
        }
    }
    std::vector<pollfd> fds;
    std::vector<std::pair<std::size_t, int>> owners;
    for (std::size_t i = 0; i < children.size(); ++i)
      for (int k = 0; k < 2; ++k)
        if (children[i].fds[k] >= 0) {
          fds.push_back({children[i].fds[k], POLLIN, 0});
          owners.emplace_back(i, k);
        }
    if (!fds.empty()) {
      const int ready = ::poll(fds.data(), fds.size(), 100);
      if (ready > 0)
        for (std::size_t j = 0; j < fds.size(); ++j)
          if (fds[j].revents & (POLLIN | POLLHUP | POLLERR))
            drain(children[owners[j].first], owners[j].second, console);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    int status = 0;
    for (pid_t pid; (pid = ::waitpid(-1, &status, WNOHANG)) > 0;) {
      for (Child& child : children) {
        if (child.pid != pid || !child.running) continue;
        child.running = false;
        if (WIFEXITED(status)) {
          child.exit_code = WEXITSTATUS(status);
          console.line("launch", child.spec->name + " exited with code " + std::to_string(child.exit_code));
        } else if (WIFSIGNALED(status)) {
          child.term_signal = WTERMSIG(status);
          console.line("launch", child.spec->name + " killed by signal " + std::to_string(child.term_signal) + " (" +
                                     strsignal(child.term_signal) + ")");
        }
        const bool crashed = child.term_signal != 0 || child.exit_code != 0;
        if (crashed && !stopping && child.spec->respawn && child.respawns < child.spec->max_respawns) {
          child.respawn_pending = true;
          child.respawn_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(child.spec->respawn_delay));
        }
      }
    }
    for (Child& child : children)
      if (child.respawn_pending && !stopping && Clock::now() >= child.respawn_at && child.fds[0] < 0 &&
          child.fds[1] < 0) {
        child.respawn_pending = false;
        ++child.respawns;
        console.line("launch", "respawning " + child.spec->name + " (" + std::to_string(child.respawns) + " of " +
                                   std::to_string(child.spec->max_respawns) + ")");
        spawn(child, console);
      }
    bool active = false;
    for (const Child& child : children)
      if (!child.server)
        active = active || child.running || child.respawn_pending || child.fds[0] >= 0 || child.fds[1] >= 0;
    // The discovery server goes last: SIGINT once every other process is done, SIGKILL after stop_timeout.
    if (!active && file_.has_discovery_server) {
      Child& server = children.front();
      if (server.running && !server_stopping) {
        server_stopping = true;
        server_kill_at = Clock::now() +
                         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(file_.stop_timeout));
        console.line("launch", "every process is done: SIGINT to the discovery server " + server.spec->name);
        ::kill(server.pid, SIGINT);
      } else if (server.running && !server_killed && Clock::now() >= server_kill_at) {
        server_killed = true;
        console.line("launch", server.spec->name + " did not stop within " +
                                   format_double(file_.stop_timeout, "%.0f") + " s: SIGKILL");
        ::kill(server.pid, SIGKILL);
      }
      active = server.running || server.fds[0] >= 0 || server.fds[1] >= 0;
    }
    if (!active) break;
  }
  progress_done.store(true);
  if (progress.joinable()) progress.join();

  int code = 0;
  nlohmann::json report = nlohmann::json::array();
  std::string summary = "---- exit report (" + file_.name + ")\n";
  for (const Child& child : children) {
    const bool ok = (child.term_signal == 0 && child.exit_code == 0) ||
                    (child.server && server_stopping && !server_killed && child.term_signal == SIGINT);
    if (!ok) code = 1;
    char line[256];
    std::snprintf(line, sizeof line, "  %-12s %s%s\n", child.spec->name.c_str(),
                  child.term_signal ? ("signal " + std::to_string(child.term_signal)).c_str()
                                    : ("exit " + std::to_string(child.exit_code)).c_str(),
                  child.respawns ? (", respawned " + std::to_string(child.respawns) + "x").c_str() : "");
    summary += line;
    report.push_back({{"name", child.spec->name},
                      {"exit_code", child.exit_code},
                      {"signal", child.term_signal},
                      {"respawns", child.respawns}});
  }
  console.block(summary);
  if (!options_.report.empty()) std::ofstream(options_.report) << report.dump(2) << '\n';
  return code;
}

}  // namespace chorus
