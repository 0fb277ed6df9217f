#include <algorithm>
#include <condition_variable>
#include <csignal>
#include <filesystem>
#include <mutex>
#include <utility>
#include <vector>

#include "chorus/app/support.hpp"
#include "chorus/cli_options.hpp"
#include "chorus/data_dir.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/environment.hpp"
#include "commands.hpp"
#include "text.hpp"

namespace chorus::monitor {

std::atomic<bool> g_stop{false};

namespace {
std::mutex g_stop_mutex;             ///< guards the wait on g_stop_changed
std::condition_variable g_stop_changed;  ///< notified by request_stop()
std::vector<std::pair<std::mutex*, std::condition_variable*>> g_stop_notices;  ///< under g_stop_mutex
}  // namespace

void request_stop() {
  std::lock_guard<std::mutex> lock(g_stop_mutex);
  g_stop.store(true);
  g_stop_changed.notify_all();
  for (auto& [mutex, cv] : g_stop_notices) {
    std::lock_guard<std::mutex> own(*mutex);  // not between the waiter's predicate check and its wait
    cv->notify_all();
  }
}

StopNotice::StopNotice(std::mutex& mutex, std::condition_variable& cv) : mutex_(mutex), cv_(cv) {
  std::lock_guard<std::mutex> lock(g_stop_mutex);
  g_stop_notices.emplace_back(&mutex_, &cv_);
}

StopNotice::~StopNotice() {
  std::lock_guard<std::mutex> lock(g_stop_mutex);
  g_stop_notices.erase(std::find(g_stop_notices.begin(), g_stop_notices.end(), std::make_pair(&mutex_, &cv_)));
}

bool sleep_unless_stopped(double seconds) {
  std::unique_lock<std::mutex> lock(g_stop_mutex);
  return !g_stop_changed.wait_for(lock, std::chrono::duration<double>(seconds), [] { return g_stop.load(); });
}

DomainObserver::Options observer_options(const CommonOptions& common) {
  DomainObserver::Options options;
  options.domain = common.domain;
  options.profiles_file = common.profiles;
  options.system = common.system;
  return options;
}

std::string participant_name(const DomainObserver& observer, const std::string& prefix) {
  ParticipantInfo info;
  return observer.find_participant(prefix, info) ? info.name : "?";
}

}  // namespace chorus::monitor

namespace {

std::string topic_list() {
  std::string text;
  for (const auto& t : chorus::monitor::chorus_topic_names()) text += (text.empty() ? "" : ", ") + t;
  return text;
}

/// Checks the options every subcommand shares; throws chorus::InputError.
void validate(const chorus::monitor::CommonOptions& common) {
  chorus::check_range("--domain", common.domain, 0, chorus::dds::kMaxDomainId);
  chorus::check_profiles_file("--profiles", common.profiles);
  chorus::dds::check_system_name(common.system);
  if (common.duration != -1.0)  // -1: until stopped
    chorus::check_range("--duration", common.duration, 0.0, 86400.0, chorus::RangeEnds::kOpenLow, "seconds");
}

/// Checks the flags of `status`; throws chorus::InputError.
void validate_status(const chorus::monitor::StatusOptions& status) {
  chorus::check_range("--lease", status.lease, 0.0, 3600.0, chorus::RangeEnds::kOpenLow, "seconds");
  chorus::check_range("--period", status.period, 0.1, 3600.0, chorus::RangeEnds::kClosed, "seconds");
}

/// Checks the flags of `echo`; throws chorus::InputError.
void validate_echo(const chorus::monitor::EchoOptions& echo) {
  chorus::check_range("--max-items", static_cast<double>(echo.max_items), 1, chorus::kNoMax);
  chorus::check_range("--count", static_cast<double>(echo.count), 0, chorus::kNoMax);
}

/// Checks the flags of `serve`; throws chorus::InputError.
void validate_serve(const chorus::monitor::ServeOptions& serve) {
  chorus::check_range("--port", serve.port, 0, 65535);
  chorus::check_range("--lease", serve.lease, 0.0, 3600.0, chorus::RangeEnds::kOpenLow, "seconds");
}

/// Checks the flags of `hz`; throws chorus::InputError.
void validate_hz(const chorus::monitor::HzOptions& hz) {
  chorus::check_range("--window", hz.window, 0.0, 3600.0, chorus::RangeEnds::kOpenLow, "seconds");
}

std::string resolve_or_throw(const std::string& name) {
  const std::string topic = chorus::monitor::resolve_topic(name);
  if (topic.empty()) throw chorus::InputError("unknown topic '" + name + "' (expected one of " + topic_list() + ")");
  return topic;
}

/// The options of every subcommand, which the flags write.
struct MonitorOptions {
  chorus::monitor::CommonOptions common;
  chorus::monitor::ListOptions list;
  chorus::monitor::HzOptions hz;
  chorus::monitor::EchoOptions echo;
  chorus::monitor::StatusOptions status;
  chorus::monitor::ServeOptions serve;
};

/// The defaults the flags show: the services' profiles file and the packaged Chart.js.
MonitorOptions default_options() {
  MonitorOptions options;
  options.common.profiles = chorus::dds::default_profiles_file();
  options.serve.chartjs = CHORUS_CHARTJS_DEFAULT;
  return options;
}

/// The subcommands, to tell which one was given.
struct Subcommands {
  CLI::App* list;
  CLI::App* hz;
  CLI::App* echo;
  CLI::App* status;
  CLI::App* serve;
};

/// The flags every subcommand shares; `duration_help` says what its --duration is.
void add_common_flags(CLI::App& sub, chorus::monitor::CommonOptions& common, const char* duration_help) {
  sub.add_option("--domain", common.domain, "DDS domain id, 0..232")->capture_default_str();
  sub.add_option("--profiles", common.profiles, "Fast DDS XML profiles file (the one the services use)")
      ->capture_default_str();
  sub.add_option("--system", common.system, "that system's topics (list: its participants only)");
  sub.add_flag("--json", common.json, "machine-readable output (JSON)");
  sub.add_flag("--once", common.once, "one snapshot, then exit");
  sub.add_option("--duration", common.duration, duration_help);
}

/// The help of a TOPIC argument.
std::string topic_help() { return "topic: " + topic_list() + " (the chorus/ prefix may be left out)"; }

/// Adds the subcommand `list` and its flags to `app`.
CLI::App* add_list_command(CLI::App& app, MonitorOptions& options) {
  auto* sub = app.add_subcommand("list", "participants and topics discovered on the domain");
  add_common_flags(*sub, options.common, "seconds to wait for discovery before the snapshot (default 2)");
  sub->add_flag("--all", options.list.all_topics, "also non-chorus topics (e.g. _fastdds_statistics_*)");
  return sub;
}

/// Adds the subcommand `hz` and its flags to `app`.
CLI::App* add_hz_command(CLI::App& app, MonitorOptions& options) {
  auto* sub = app.add_subcommand("hz", "sample rate of a topic (and steps/s for chorus/transitions)");
  add_common_flags(*sub, options.common, "--once: seconds to measure (default: the window)");
  sub->add_option("topic", options.hz.topic, topic_help())->required();
  sub->add_option("--window", options.hz.window, "seconds of arrivals the statistics cover, (0, 3600]")
      ->capture_default_str();
  return sub;
}

/// Adds the subcommand `echo` and its flags to `app`.
CLI::App* add_echo_command(CLI::App& app, MonitorOptions& options) {
  auto& echo = options.echo;
  auto* sub = app.add_subcommand("echo", "samples of a topic as readable text (large arrays summarised)");
  add_common_flags(*sub, options.common, "--once: seconds to wait for a sample (default 10)");
  sub->add_option("topic", echo.topic, topic_help())->required();
  sub->add_flag("--full", echo.full, "print arrays and long strings in full");
  sub->add_option("--max-items", echo.max_items, "arrays longer than this are summarised")->capture_default_str();
  sub->add_option("--count", echo.count, "exit after this many samples (0 = until interrupted)")->capture_default_str();
  return sub;
}

/// Adds the subcommand `status` and its flags to `app`.
CLI::App* add_status_command(CLI::App& app, MonitorOptions& options) {
  auto& status = options.status;
  auto* sub = app.add_subcommand("status", "live table of the actor and the learners");
  add_common_flags(*sub, options.common,
                   "--once: seconds to collect before the snapshot (default 3, with --transport 6)");
  sub->add_option("--lease", status.lease, "seconds without status after which a process shows as gone")
      ->capture_default_str();
  sub->add_option("--period", status.period, "seconds between refreshes")->capture_default_str();
  sub->add_flag("--transport", status.transport,
                "also Fast DDS statistics per writer/reader (services started with chorus-statistics.xml)");
  return sub;
}

/// Adds the subcommand `serve` and its flags to `app`.
CLI::App* add_serve_command(CLI::App& app, MonitorOptions& options) {
  auto& serve = options.serve;
  auto* sub = app.add_subcommand("serve", "live web dashboard of the domain (or of a finished run: --out)");
  add_common_flags(*sub, options.common, "unused");
  sub->add_option("--port", serve.port, "TCP port, 0..65535 (0 = any free one, printed)")->capture_default_str();
  sub->add_option("--bind", serve.bind, "address to listen on")->capture_default_str();
  sub->add_option("--out", serve.out_dir, "serve this finished run's output directory (its curves.csv files)");
  sub->add_option("--chartjs", serve.chartjs, "Chart.js file to serve")->capture_default_str();
  sub->add_option("--lease", serve.lease, "seconds without status after which a process shows as gone")
      ->capture_default_str();
  return sub;
}

/// Checks the flags of the subcommand given (resolving its topic) and runs it; returns its exit code.
int run_command(const Subcommands& commands, MonitorOptions& options) {
  using namespace chorus::monitor;
  if (*commands.list) return run_list(options.common, options.list);
  if (*commands.serve) {
    validate_serve(options.serve);
    return run_serve(options.common, options.serve);
  }
  if (*commands.hz) {
    options.hz.topic = resolve_or_throw(options.hz.topic);
    validate_hz(options.hz);
    return run_hz(options.common, options.hz);
  }
  if (*commands.echo) {
    options.echo.topic = resolve_or_throw(options.echo.topic);
    validate_echo(options.echo);
    return run_echo(options.common, options.echo);
  }
  validate_status(options.status);
  return run_status(options.common, options.status);
}

}  // namespace

int main(int argc, char** argv) {
  MonitorOptions options = default_options();
  CLI::App app{"chorus-monitor: watch a running chorus system over DDS (read-only: it never writes a sample).",
               "chorus-monitor"};
  app.require_subcommand(0, 1);  // none: InputError below, so an unknown word is named as such
  // In the order of --help.
  const Subcommands commands{add_list_command(app, options), add_hz_command(app, options),
                             add_echo_command(app, options), add_status_command(app, options),
                             add_serve_command(app, options)};
  return chorus::run_cli(app, argc, argv, [&]() -> int {
    if (app.get_subcommands().empty())
      throw chorus::InputError("a subcommand is required: list, hz, echo, status or serve (see --help)");
    validate(options.common);
    return chorus::app::run_until_signalled([&] { return run_command(commands, options); },
                                            chorus::monitor::request_stop);
  });
}
