#pragma once
// Small pieces shared by the service processes (header-only; no DDS here).
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <system_error>

#include "chorus/environment.hpp"
#include "chorus/random.hpp"

namespace chorus::service {

/// Steady clock of the services' loops and deadlines.
using Clock = std::chrono::steady_clock;

/// Seconds elapsed since `start`.
inline double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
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

namespace detail {
inline std::atomic<void (*)()> stop_hook{nullptr};
inline void on_stop_signal(int) {
  if (auto hook = stop_hook.load()) hook();
}
}  // namespace detail

/// Runs `service.Run()` with SIGINT and SIGTERM calling `service.Stop()` (which only sets a
/// flag); returns Run()'s exit code.
template <class Service>
int run_until_signalled(Service& service) {
  static Service* current = nullptr;
  current = &service;
  detail::stop_hook.store([] { current->Stop(); });
  std::signal(SIGINT, detail::on_stop_signal);
  std::signal(SIGTERM, detail::on_stop_signal);
  const int code = service.Run();
  detail::stop_hook.store(nullptr);
  return code;
}

}  // namespace chorus::service
