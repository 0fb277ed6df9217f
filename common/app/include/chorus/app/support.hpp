#pragma once
// The application layer shared by the services and tools (header-only; no DDS here): ids,
// the executable's directory, logging, output checks and stop signals.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <pthread.h>
#include <signal.h>

#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "chorus/data_dir.hpp"
#include "chorus/environment.hpp"
#include "chorus/app/timing.hpp"
#include "chorus/random.hpp"

namespace chorus::app {

using ::chorus::executable_dir;  ///< chorus/data_dir.hpp

/// `items` joined by `separator`.
inline std::string join(const std::vector<std::string>& items, const std::string& separator = ", ") {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

/// A non-zero 64-bit id for this process, from entropy, time and pid (actor / learner ids).
inline std::uint64_t derive_process_id() {
  std::random_device device;
  const std::uint64_t entropy = (static_cast<std::uint64_t>(device()) << 32) ^ device();
  const auto now = static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  const std::uint64_t id = mix_seed(entropy ^ mix_seed(now) ^ static_cast<std::uint64_t>(::getpid()));
  return id == 0 ? 1 : id;
}

/// A non-zero 32-bit stream epoch, new at every start of an actor: entropy mixed with the
/// clock in nanoseconds and the pid. (Whole seconds were not enough: an actor restarted within
/// the same second under a fixed --actor-id reused its epoch, and learners took the new stream
/// for duplicates of the old one.)
inline std::uint32_t derive_epoch() {
  const auto epoch = static_cast<std::uint32_t>(derive_process_id() >> 32);
  return epoch == 0 ? 1 : epoch;
}

/// Creates output directory `dir` (with its parents) and checks that a file can be written in
/// it, by creating and removing a probe file (a permission check alone is wrong for root and on
/// read-only mounts). Throws InputError naming `flag`, `dir` and the reason. The services call
/// it at start, so a bad --out fails at once, not at the end of an hour of learning.
inline void prepare_output_dir(const std::string& flag, const std::string& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(flag + " '" + dir + "': cannot create the directory (" + ec.message() + ")");
  if (!std::filesystem::is_directory(dir, ec)) throw InputError(flag + " '" + dir + "' is not a directory");
  const std::filesystem::path probe =
      std::filesystem::path(dir) / (".chorus-write-probe-" + std::to_string(::getpid()));
  const bool writable = static_cast<bool>(std::ofstream(probe) << "probe\n");
  std::filesystem::remove(probe, ec);
  if (!writable) throw InputError(flag + " '" + dir + "': the directory is not writable");
}

/// Sets spdlog's level from its name and the line pattern "TIME LEVEL WHO: message";
/// throws InputError for an unknown level name.
inline void configure_logging(const std::string& level_name, const std::string& who) {
  const auto level = spdlog::level::from_str(level_name);
  if (level == spdlog::level::off && level_name != "off")
    throw InputError("--log-level '" + level_name + "' is not one of trace, debug, info, warn, error, off");
  spdlog::set_level(level);
  spdlog::set_pattern("%H:%M:%S.%e %^%l%$ " + who + ": %v");
}

/// Runs `run()` and calls `stop()` on SIGINT or SIGTERM; returns run()'s exit code. The
/// signals are blocked in every thread and taken by one watcher thread (sigwait), so stop()
/// runs as ordinary code: it may lock and notify (wake the loop) rather than only set a flag
/// that the loop polls. SIGPIPE is ignored (a closed pipe is an error, not a death). Children
/// started meanwhile must clear their signal mask (they inherit it across exec).
inline int run_until_signalled(const std::function<int()>& run, const std::function<void()>& stop) {
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGUSR2);  // the watcher's own "run() returned"
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);  // inherited by every thread made from here on
  std::signal(SIGPIPE, SIG_IGN);
  std::thread watcher([&stop, stop_signals] {
    for (int sig = 0; sigwait(&stop_signals, &sig) == 0 && sig != SIGUSR2;) {
      spdlog::info("{}: stopping", sig == SIGINT ? "SIGINT" : "SIGTERM");  // a lost signal shows as its absence
      stop();
    }
  });
  struct EndWatcher {  // also when run() throws (bad input found late): the watcher must end first
    std::thread& thread;
    ~EndWatcher() {
      pthread_kill(thread.native_handle(), SIGUSR2);
      thread.join();
    }
  } end_watcher{watcher};
  return run();
}

/// run_until_signalled() of `service.Run()` and `service.Stop()`.
template <class Service>
int run_until_signalled(Service& service) {
  return run_until_signalled([&service] { return service.Run(); }, [&service] { service.Stop(); });
}

}  // namespace chorus::app
