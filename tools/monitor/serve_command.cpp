// `chorus-monitor serve`: one web page of the domain (or of a finished run's output directory):
// learning curves, importance-weight statistics, lag and gaps over steps, the actors' rates and
// the events, pushed to the browser with server-sent events. Read-only on DDS.
#include <httplib.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "chorus/app/timing.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/environment.hpp"
#include "commands.hpp"
#include "dashboard_model.hpp"

namespace chorus::monitor {
namespace {

using app::seconds_since;

using dashboard::DashboardModel;

std::string read_file(const std::string& path, const std::string& flag) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(flag + " '" + path + "' is not a readable file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Feeds every curves.csv under `dir` (a chorus-launch or chorus-experiment output) into the
/// model: the mean over trials per (method, task, step), keyed by task when one method was run.
void load_finished_run(const std::string& dir, DashboardModel& model) {
  if (!std::filesystem::is_directory(dir)) throw InputError("--out '" + dir + "' is not a directory");
  std::map<std::tuple<std::string, std::string, std::uint64_t>, std::pair<double, int>> sums;
  std::map<std::string, std::string> metric_of;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.path().filename() != "curves.csv") continue;
    std::ifstream in(entry.path());
    std::string line;
    std::getline(in, line);  // header: method,trial,step,task,metric,value
    while (std::getline(in, line)) {
      std::stringstream row(line);
      std::string method, trial, step, task, metric, value;
      if (!std::getline(row, method, ',') || !std::getline(row, trial, ',') || !std::getline(row, step, ',') ||
          !std::getline(row, task, ',') || !std::getline(row, metric, ',') || !std::getline(row, value))
        throw InputError(entry.path().string() + ": malformed row '" + line + "'");
      auto& [sum, count] = sums[{method, task, std::stoull(step)}];
      sum += std::stod(value);
      ++count;
      metric_of[task] = metric;
    }
  }
  if (sums.empty()) throw InputError("--out '" + dir + "' holds no curves.csv");
  std::map<std::string, int> methods;
  for (const auto& [key, value] : sums) methods[std::get<0>(key)] = 1;
  for (const auto& [key, value] : sums) {
    const auto& [method, task, step] = key;
    const std::string name = methods.size() > 1 ? method + "/" + task : task;
    model.on_curve_row(name, metric_of[task], step, value.first / value.second);
  }
}

/// GET /, /chart.js, /api/state (JSON) and /api/events (the state every second, as
/// server-sent events, until the client leaves or the server stops).
void add_routes(httplib::Server& server, DashboardModel& model, const std::string& chartjs,
                std::chrono::steady_clock::time_point start) {
  server.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(dashboard::dashboard_page(), "text/html; charset=utf-8");
  });
  server.Get("/chart.js", [&chartjs](const httplib::Request&, httplib::Response& res) {
    res.set_content(chartjs, "application/javascript");
  });
  server.Get("/api/state", [&model, start](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(model.state_json(seconds_since(start)).dump(), "application/json");
  });
  server.Get("/api/events", [&model, start](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_chunked_content_provider("text/event-stream", [&model, start](std::size_t, httplib::DataSink& sink) {
      if (g_stop.load()) return false;
      const std::string event = "data: " + model.state_json(seconds_since(start)).dump() + "\n\n";
      if (!sink.write(event.data(), event.size())) return false;
      return sleep_unless_stopped(1.0);
    });
  });
}

/// Binds `server` as `options` say; returns the port. Throws InputError when it cannot.
int bind(httplib::Server& server, const ServeOptions& options) {
  const int port = options.port == 0 ? server.bind_to_any_port(options.bind)
                                     : (server.bind_to_port(options.bind, options.port) ? options.port : -1);
  if (port < 0) throw InputError("cannot listen on " + options.bind + ":" + std::to_string(options.port));
  return port;
}

}  // namespace

int run_serve(const CommonOptions& common, const ServeOptions& options) {
  const std::string chartjs = read_file(options.chartjs, "--chartjs");
  const auto start = std::chrono::steady_clock::now();
  DashboardModel model(options.lease);
  std::unique_ptr<DomainObserver> observer;
  if (!options.out_dir.empty()) {
    load_finished_run(options.out_dir, model);
  } else {
    DomainObserver::Options o = observer_options(common);
    o.name = "chorus-monitor-serve";
    observer = std::make_unique<DomainObserver>(o);
    namespace t = dds::topics;
    observer->subscribe(t::kActorStatus, true, [&](const nlohmann::json& d, const SampleMeta&) {
      model.on_actor(d, seconds_since(start));
    });
    observer->subscribe(t::kLearnerStatus, true, [&](const nlohmann::json& d, const SampleMeta&) {
      model.on_learner(d, seconds_since(start));
    });
  }
  httplib::Server server;
  add_routes(server, model, chartjs, start);
  const int port = bind(server, options);
  std::thread http([&] { server.listen_after_bind(); });
  const std::string what = options.out_dir.empty() ? "domain " + std::to_string(common.domain) : options.out_dir;
  std::printf("chorus-monitor serve: serving http://%s:%d/ (%s)%s\n", options.bind.c_str(), port, what.c_str(),
              options.bind == "127.0.0.1" ? "; loopback only (--bind 0.0.0.0 to serve other hosts)" : "");
  std::fflush(stdout);
  while (sleep_unless_stopped(3600.0)) {
  }
  server.stop();
  http.join();
  if (observer) observer->close();
  return 0;
}

}  // namespace chorus::monitor
