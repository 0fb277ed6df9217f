#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <deque>
#include <iostream>
#include <mutex>

#include "commands.hpp"
#include "text.hpp"

namespace chorus::monitor {
namespace {

std::string wall_time(double unix_seconds) {
  const auto secs = static_cast<std::time_t>(unix_seconds);
  std::tm tm{};
  localtime_r(&secs, &tm);
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%02d:%02d:%02d.%03d", tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(std::fmod(unix_seconds, 1.0) * 1000));
  return buffer;
}

struct Received {
  nlohmann::json data;
  SampleMeta meta;
};

}  // namespace

int run_echo(const CommonOptions& common, const EchoOptions& options) {
  DomainObserver observer(observer_options(common));
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<Received> queue;
  StopNotice stop_notice(mutex, cv);  // Ctrl-C ends the wait below at once
  CloseOnExit close_first{observer};
  observer.subscribe(options.topic, true, [&](const nlohmann::json& data, const SampleMeta& meta) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (queue.size() < 1000) queue.push_back({data, meta});  // a slow terminal drops, never blocks DDS
    }
    cv.notify_one();
  });
  SummaryLimits limits;
  limits.max_items = options.full ? SIZE_MAX : options.max_items;
  limits.max_chars = options.full ? SIZE_MAX : 120;
  const long wanted = common.once ? 1 : options.count;
  const double timeout = common.duration > 0 ? common.duration : 10.0;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout));
  long printed = 0;
  while (!g_stop.load() && (wanted == 0 || printed < wanted)) {
    Received r;
    {
      std::unique_lock<std::mutex> lock(mutex);
      const auto ready = [&] { return !queue.empty() || g_stop.load(); };
      if (common.once)
        cv.wait_until(lock, deadline, ready);
      else
        cv.wait(lock, ready);
      if (queue.empty()) break;  // stopped, or --once's deadline passed
      r = std::move(queue.front());
      queue.pop_front();
    }
    const std::string writer = participant_name(observer, r.meta.participant_guid);
    if (common.json) {
      nlohmann::json line = {{"topic", options.topic},
                             {"writer", writer},
                             {"writer_guid", r.meta.writer_guid},
                             {"source_time", r.meta.source_time},
                             {"instance_state", r.meta.instance_state},
                             {"valid_data", r.meta.valid_data}};
      if (r.meta.valid_data) line["data"] = options.full ? r.data : summarize(r.data, limits);
      std::cout << line.dump() << std::endl;
    } else if (!r.meta.valid_data) {
      std::cout << "# " << options.topic << " instance " << r.meta.instance_state << " (writer " << writer << ")\n---"
                << std::endl;
    } else {
      std::cout << "# " << options.topic << " from " << writer << " at " << wall_time(r.meta.source_time) << ", "
                << r.meta.bytes << " bytes\n"
                << to_text(r.data, limits) << "---" << std::endl;
    }
    if (r.meta.valid_data) ++printed;
  }
  if (common.once && printed == 0) {
    std::cerr << "chorus-monitor: no sample on " << options.topic << " within " << fmt(timeout) << " s" << std::endl;
    return 1;
  }
  return 0;
}

}  // namespace chorus::monitor
