#include <cmath>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>

#include "chorus/dds/bus.hpp"
#include "commands.hpp"
#include "text.hpp"

namespace chorus::monitor {
namespace {

struct Arrival {
  Clock::time_point time;
  std::size_t steps;
  std::size_t bytes;
  std::string writer;  // participant GUID prefix
};

/// Rate statistics of the arrivals in a window.
nlohmann::json rate_report(const std::deque<Arrival>& arrivals, const std::string& topic, double window,
                           const DomainObserver& observer) {
  nlohmann::json out = {{"topic", topic}, {"window_s", window}, {"samples", arrivals.size()}};
  std::size_t writers = 0;
  for (const auto& e : observer.endpoints()) writers += e.alive && e.writer && e.topic == topic;
  out["writers"] = writers;
  const bool transitions = topic == chorus::dds::topics::kTransitions;
  if (arrivals.size() < 2) {
    out["rate_hz"] = 0.0;
    if (transitions) out["steps_per_second"] = 0.0;
    out["bytes_per_second"] = 0.0;
    return out;
  }
  const double span = std::chrono::duration<double>(arrivals.back().time - arrivals.front().time).count();
  double sum = 0, sum_sq = 0, lo = INFINITY, hi = 0;
  std::size_t steps = 0, bytes = 0;
  for (std::size_t i = 1; i < arrivals.size(); ++i) {
    const double dt = std::chrono::duration<double>(arrivals[i].time - arrivals[i - 1].time).count();
    sum += dt;
    sum_sq += dt * dt;
    lo = std::min(lo, dt);
    hi = std::max(hi, dt);
    steps += arrivals[i].steps;
    bytes += arrivals[i].bytes;
  }
  const auto n = static_cast<double>(arrivals.size() - 1);
  const double mean = sum / n;
  out["rate_hz"] = span > 0 ? n / span : 0.0;
  out["mean_interval_s"] = mean;
  out["min_interval_s"] = lo;
  out["max_interval_s"] = hi;
  out["std_interval_s"] = std::sqrt(std::max(0.0, sum_sq / n - mean * mean));
  out["bytes_per_second"] = span > 0 ? static_cast<double>(bytes) / span : 0.0;
  if (transitions) out["steps_per_second"] = span > 0 ? static_cast<double>(steps) / span : 0.0;
  struct WriterSpan {
    Clock::time_point first, last;
    std::size_t count = 0;
  };
  std::map<std::string, WriterSpan> per_writer;
  for (const auto& a : arrivals) {
    auto& w = per_writer[a.writer];
    if (w.count++ == 0) w.first = a.time;
    w.last = a.time;
  }
  nlohmann::json by_writer = nlohmann::json::array();
  for (const auto& [prefix, w] : per_writer) {
    const double own_span = std::chrono::duration<double>(w.last - w.first).count();
    by_writer.push_back({{"participant", participant_name(observer, prefix)},
                         {"guid", prefix},
                         {"samples", w.count},
                         {"rate_hz", own_span > 0 ? static_cast<double>(w.count - 1) / own_span : 0.0}});
  }
  out["by_writer"] = by_writer;
  return out;
}

void print_text(const nlohmann::json& r) {
  if (r["samples"].get<std::size_t>() < 2) {
    std::cout << r["topic"].get<std::string>() << ": " << r["samples"] << " sample(s) in the last "
              << fmt(r["window_s"].get<double>()) << " s (" << r["writers"] << " writer(s)): no rate yet" << std::endl;
    return;
  }
  std::cout << r["topic"].get<std::string>() << ": average rate " << fmt(r["rate_hz"].get<double>(), 4) << " Hz";
  if (r.contains("steps_per_second"))
    std::cout << ", " << fmt_si(r["steps_per_second"].get<double>()) << " transitions/s";
  std::cout << ", " << fmt_si(r["bytes_per_second"].get<double>()) << "B/s\n"
            << "  interval min " << fmt(r["min_interval_s"].get<double>()) << " s  max "
            << fmt(r["max_interval_s"].get<double>()) << " s  std " << fmt(r["std_interval_s"].get<double>())
            << " s  window " << r["samples"] << " samples / " << fmt(r["window_s"].get<double>()) << " s, "
            << r["writers"] << " writer(s)" << std::endl;
  if (r.contains("by_writer") && r["by_writer"].size() > 1)
    for (const auto& w : r["by_writer"])
      std::cout << "    " << w["participant"].get<std::string>() << ": " << fmt(w["rate_hz"].get<double>(), 4) << " Hz\n";
}

}  // namespace

int run_hz(const CommonOptions& common, const HzOptions& options) {
  DomainObserver observer(observer_options(common));
  std::mutex mutex;
  std::deque<Arrival> arrivals;
  CloseOnExit close_first{observer};
  // --once measures --duration seconds (default: the window), all of it.
  const double window_s = common.once && common.duration > 0 ? common.duration : options.window;
  const auto window = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(window_s));
  observer.subscribe(options.topic, false, [&](const nlohmann::json&, const SampleMeta& meta) {
    if (!meta.valid_data) return;
    std::lock_guard<std::mutex> lock(mutex);
    arrivals.push_back({meta.received, meta.steps, meta.bytes, meta.participant_guid});
  });
  auto report = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    const auto now = Clock::now();
    while (!arrivals.empty() && now - arrivals.front().time > window) arrivals.pop_front();
    return rate_report(arrivals, options.topic, window_s, observer);
  };
  if (common.once) {
    sleep_unless_stopped(window_s);
    const auto r = report();
    if (common.json) std::cout << r.dump(2) << std::endl;
    else print_text(r);
    return 0;
  }
  while (sleep_unless_stopped(1.0)) {
    const auto r = report();
    if (common.json) std::cout << r.dump() << std::endl;
    else print_text(r);
  }
  return 0;
}

}  // namespace chorus::monitor
