#pragma once
#include <atomic>
#include <map>
#include <string>
#include <vector>

#include "chorus/app/wake_fd.hpp"

namespace chorus {

/// One process of a launch file.
struct LaunchProcess {
  std::string name;               ///< log prefix, unique
  std::string command;            ///< executable: a name next to chorus-launch, on PATH, or a path
  std::vector<std::string> args;  ///< after ${var} substitution
  bool respawn = false;           ///< restart after a crash (non-zero exit or signal)
  int max_respawns = 3;           ///< respawns at most
  double respawn_delay = 1.0;     ///< seconds before a respawn
};

/// A Fast DDS discovery server started by the launcher before every process (launch-file
/// entry `discovery_server:`); the processes find it through ROS_DISCOVERY_SERVER.
struct DiscoveryServerEntry {
  std::string name = "discovery";            ///< log prefix
  /// The server binary (fastdds-tools); it must bind the port itself (not a wrapper that forks).
  std::string command = "fast-discovery-server";
  int id = 0;                                ///< server id (GUID prefix), 0..255, as fastdds discovery -i
  std::string address = "127.0.0.1";         ///< IPv4 address it listens on
  int port = 11811;                          ///< UDP port it listens on
  double ready_timeout = 10.0;               ///< seconds to wait until it listens
  /// ADDRESS:PORT (the launch-file variable ${discovery_server}).
  std::string locator() const { return address + ":" + std::to_string(port); }
  /// The ROS_DISCOVERY_SERVER value: the locator at position `id` of a ';'-separated list.
  std::string environment_value() const { return std::string(static_cast<std::size_t>(id), ';') + locator(); }
  /// The server as a launched process.
  LaunchProcess process() const;
};

/// A parsed launch file (YAML; see deploy/launch/*.yaml and docs/distributed.md, "Launching").
struct LaunchFile {
  std::string name;
  std::map<std::string, std::string> vars;  ///< ${name} values: file `vars:`, then --set, then built-ins
  std::vector<LaunchProcess> processes;
  bool has_discovery_server = false;      ///< a `discovery_server:` entry was given
  DiscoveryServerEntry discovery_server;  ///< valid when has_discovery_server
  double stop_timeout = 15.0;  ///< seconds between the forwarded signal and SIGKILL

  /// Reads `path`, applies `overrides` (--set NAME=VALUE) and substitutes ${var} in the
  /// commands and arguments; throws InputError naming the file and the problem.
  static LaunchFile load(const std::string& path, const std::map<std::string, std::string>& overrides);
};

/// Options of chorus-launch beside the file.
struct LaunchOptions {
  double progress_period = 0.0;  ///< > 0: print a progress table from the status topics this often
  std::string report;            ///< if set: write the exit report JSON here
  bool dry_run = false;          ///< print the resolved command lines and start nothing
};

/// Starts the processes of a launch file, prefixes and interleaves their output, forwards
/// SIGINT/SIGTERM (then SIGKILL after stop_timeout), respawns crashed processes when asked,
/// and reports each exit code. A discovery server is started first (and waited for until it
/// listens) and stopped last.
class Launcher {
 public:
  /// Keeps copies of the file and options.
  Launcher(LaunchFile file, LaunchOptions options);
  /// Runs until every process has exited; returns 0 when all exited 0, 1 otherwise.
  int Run();
  /// Requests a stop and wakes the supervisor: the signal is forwarded to every child
  /// (async-signal-safe).
  void Stop() {
    stop_.store(true);
    wake_.notify();
  }

 private:
  LaunchFile file_;
  LaunchOptions options_;
  std::atomic<bool> stop_{false};
  app::WakeFd wake_;  ///< wakes the supervisor's poll(): Stop()
};

}  // namespace chorus
