#pragma once
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <string>

#include "chorus/dds/observer.hpp"

namespace chorus::monitor {

/// Options every subcommand takes.
struct CommonOptions {
  int domain = 0;             ///< DDS domain id
  std::string profiles;       ///< Fast DDS XML profiles file (the services' file)
  std::string system;         ///< --system: that system only (list) / its topics (the others); empty: unnamed
  bool json = false;          ///< machine-readable output
  bool once = false;          ///< one snapshot, then exit
  double duration = -1.0;     ///< seconds to collect before a snapshot (< 0: the command's default)
};

/// Options of `list`.
struct ListOptions {
  bool all_topics = false;  ///< also non-chorus topics (Fast DDS statistics, other applications)
};

/// Options of `hz`.
struct HzOptions {
  std::string topic;
  double window = 5.0;  ///< seconds of arrivals the statistics cover
};

/// Options of `echo`.
struct EchoOptions {
  std::string topic;
  bool full = false;           ///< print arrays and strings in full
  std::size_t max_items = 8;   ///< arrays longer than this are summarized
  long count = 0;              ///< stop after this many samples (0 = until interrupted)
};

/// Options of `status`.
struct StatusOptions {
  double lease = 5.0;       ///< seconds without a status sample after which a process shows as gone;
                            ///< above the status period plus the longest stall of a lossless actor
                            ///< blocked on a dead learner (up to the 4 s participant lease)
  double period = 1.0;      ///< seconds between refreshes of the live table
  bool transport = false;   ///< also the Fast DDS statistics per writer / reader
};

/// Options of `serve`.
struct ServeOptions {
  std::string bind = "127.0.0.1";  ///< address to listen on (loopback unless asked otherwise)
  int port = 8000;                 ///< TCP port; 0 = any free one (printed at start)
  std::string out_dir;             ///< serve a finished run's output directory instead of the domain
  std::string chartjs;             ///< Chart.js file to serve (Debian's libjs-chart.js)
  double lease = 5.0;              ///< seconds without status after which a process shows as gone
};

/// Set by SIGINT / SIGTERM: live commands end their loop and exit 0.
extern std::atomic<bool> g_stop;

/// Sets g_stop and wakes every sleep_unless_stopped() at once (SIGINT / SIGTERM's watcher calls it).
void request_stop();

/// Sleeps up to `seconds`, woken at once by request_stop(); false when stopped.
bool sleep_unless_stopped(double seconds);

/// While it lives, request_stop() also notifies a command's own condition variable `cv`
/// (under `mutex`), so a wait on it with `g_stop` in its predicate ends at once.
class StopNotice {
 public:
  StopNotice(std::mutex& mutex, std::condition_variable& cv);
  ~StopNotice();
  StopNotice(const StopNotice&) = delete;
  StopNotice& operator=(const StopNotice&) = delete;

 private:
  std::mutex& mutex_;
  std::condition_variable& cv_;
};

/// Closes an observer when it goes out of scope; declare it after what the observer's
/// callbacks use, so the callbacks stop before that is destroyed.
struct CloseOnExit {
  DomainObserver& observer;
  ~CloseOnExit() { observer.close(); }
};

/// The DomainObserver of `common`.
DomainObserver::Options observer_options(const CommonOptions& common);

/// `chorus-monitor list`; returns the exit code.
int run_list(const CommonOptions& common, const ListOptions& options);
/// `chorus-monitor hz TOPIC`; returns the exit code.
int run_hz(const CommonOptions& common, const HzOptions& options);
/// `chorus-monitor echo TOPIC`; returns the exit code.
int run_echo(const CommonOptions& common, const EchoOptions& options);
/// `chorus-monitor status`; returns the exit code.
int run_status(const CommonOptions& common, const StatusOptions& options);
/// `chorus-monitor serve`: the live web dashboard (or a finished run's); returns the exit code.
int run_serve(const CommonOptions& common, const ServeOptions& options);

/// Participant name for a GUID prefix, "?" when unknown.
std::string participant_name(const DomainObserver& observer, const std::string& prefix);

}  // namespace chorus::monitor
