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

/// The flags of `serve`.
void add_serve_flags(CLI::App& sub, chorus::monitor::ServeOptions& serve) {
  sub.add_option("--port", serve.port, "TCP port, 0..65535 (0 = any free one, printed)")->capture_default_str();
  sub.add_option("--bind", serve.bind, "address to listen on")->capture_default_str();
  sub.add_option("--out", serve.out_dir, "serve this finished run's output directory (its curves.csv files)");
  sub.add_option("--chartjs", serve.chartjs, "Chart.js file to serve")->capture_default_str();
  sub.add_option("--lease", serve.lease, "seconds without status after which a process shows as gone")
      ->capture_default_str();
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

std::string resolve_or_throw(const std::string& name) {
  const std::string topic = chorus::monitor::resolve_topic(name);
  if (topic.empty()) throw chorus::InputError("unknown topic '" + name + "' (expected one of " + topic_list() + ")");
  return topic;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace chorus::monitor;
  CommonOptions common;
  common.profiles = chorus::dds::default_profiles_file();
  ListOptions list;
  HzOptions hz;
  EchoOptions echo;
  StatusOptions status;
  ServeOptions serve;
  serve.chartjs = CHORUS_CHARTJS_DEFAULT;

  CLI::App app{"chorus-monitor: watch a running chorus system over DDS (read-only: it never writes a sample).",
               "chorus-monitor"};
  app.require_subcommand(0, 1);  // none: InputError below, so an unknown word is named as such
  auto add_common = [&](CLI::App* sub, const char* duration_help) {
    sub->add_option("--domain", common.domain, "DDS domain id, 0..232")->capture_default_str();
    sub->add_option("--profiles", common.profiles, "Fast DDS XML profiles file (the one the services use)")
        ->capture_default_str();
    sub->add_option("--system", common.system, "that system's topics (list: its participants only)");
    sub->add_flag("--json", common.json, "machine-readable output (JSON)");
    sub->add_flag("--once", common.once, "one snapshot, then exit");
    sub->add_option("--duration", common.duration, duration_help);
  };

  auto* list_cmd = app.add_subcommand("list", "participants and topics discovered on the domain");
  add_common(list_cmd, "seconds to wait for discovery before the snapshot (default 2)");
  list_cmd->add_flag("--all", list.all_topics, "also non-chorus topics (e.g. _fastdds_statistics_*)");

  auto* hz_cmd = app.add_subcommand("hz", "sample rate of a topic (and steps/s for chorus/transitions)");
  add_common(hz_cmd, "--once: seconds to measure (default: the window)");
  hz_cmd->add_option("topic", hz.topic, "topic: " + topic_list() + " (the chorus/ prefix may be left out)")->required();
  hz_cmd->add_option("--window", hz.window, "seconds of arrivals the statistics cover, (0, 3600]")->capture_default_str();

  auto* echo_cmd = app.add_subcommand("echo", "samples of a topic as readable text (large arrays summarised)");
  add_common(echo_cmd, "--once: seconds to wait for a sample (default 10)");
  echo_cmd->add_option("topic", echo.topic, "topic: " + topic_list() + " (the chorus/ prefix may be left out)")
      ->required();
  echo_cmd->add_flag("--full", echo.full, "print arrays and long strings in full");
  echo_cmd->add_option("--max-items", echo.max_items, "arrays longer than this are summarised")->capture_default_str();
  echo_cmd->add_option("--count", echo.count, "exit after this many samples (0 = until interrupted)")
      ->capture_default_str();

  auto* status_cmd = app.add_subcommand("status", "live table of the actor and the learners");
  add_common(status_cmd, "--once: seconds to collect before the snapshot (default 3, with --transport 6)");
  status_cmd->add_option("--lease", status.lease, "seconds without status after which a process shows as gone")
      ->capture_default_str();
  status_cmd->add_option("--period", status.period, "seconds between refreshes")->capture_default_str();
  status_cmd->add_flag("--transport", status.transport,
                       "also Fast DDS statistics per writer/reader (services started with chorus-statistics.xml)");

  auto* serve_cmd = app.add_subcommand("serve", "live web dashboard of the domain (or of a finished run: --out)");
  add_common(serve_cmd, "unused");
  add_serve_flags(*serve_cmd, serve);

  return chorus::run_cli(app, argc, argv, [&]() -> int {
    if (app.get_subcommands().empty())
      throw chorus::InputError("a subcommand is required: list, hz, echo, status or serve (see --help)");
    validate(common);
    auto run_command = [&]() -> int {
      if (*list_cmd) return run_list(common, list);
      if (*serve_cmd) {
        validate_serve(serve);
        return run_serve(common, serve);
      }
      if (*hz_cmd) {
        hz.topic = resolve_or_throw(hz.topic);
        chorus::check_range("--window", hz.window, 0.0, 3600.0, chorus::RangeEnds::kOpenLow, "seconds");
        return run_hz(common, hz);
      }
      if (*echo_cmd) {
        echo.topic = resolve_or_throw(echo.topic);
        validate_echo(echo);
        return run_echo(common, echo);
      }
      validate_status(status);
      return run_status(common, status);
    };
    return chorus::app::run_until_signalled(run_command, chorus::monitor::request_stop);
  });
}
