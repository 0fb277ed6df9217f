// chorus-dashboard: serves a live web page of a running chorus system: every task's learning
// curve, the learners' and actors' status, refreshed every second. Read-only on DDS.
#include <httplib.h>
#include <pthread.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "chorus/cli_options.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/dds/observer.hpp"
#include "dashboard_model.hpp"

namespace {

struct DashboardConfig {
  int domain = 0;
  std::string profiles;
  std::string host = "127.0.0.1";
  int port = 8080;
  std::string chartjs = CHORUS_CHARTJS_DEFAULT;
};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw chorus::InputError("--chartjs '" + path + "' is not a readable file (Debian: libjs-chart.js)");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void validate(const DashboardConfig& c) {
  if (c.domain < 0 || c.domain > chorus::dds::kMaxDomainId)
    throw chorus::InputError("--domain " + std::to_string(c.domain) + " is out of range (expected 0.." +
                             std::to_string(chorus::dds::kMaxDomainId) + ")");
  if (c.port < 0 || c.port > 65535)
    throw chorus::InputError("--port " + std::to_string(c.port) + " is out of range (expected 0..65535, 0 = any free)");
}

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void add_routes(httplib::Server& server, const chorus::dashboard::DashboardModel& model, const std::string& chartjs) {
  server.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(chorus::dashboard::dashboard_page(), "text/html; charset=utf-8");
  });
  server.Get("/chart.js", [&chartjs](const httplib::Request&, httplib::Response& res) {
    res.set_content(chartjs, "application/javascript");
  });
  server.Get("/api/state", [&model](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(model.state_json(seconds_now()).dump(), "application/json");
  });
}

/// Serves until SIGINT or SIGTERM (waited for with sigwait: no polling).
int serve(const DashboardConfig& config) {
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);  // every thread started below inherits it

  const std::string chartjs = read_file(config.chartjs);
  chorus::dashboard::DashboardModel model;
  chorus::monitor::DomainObserver::Options options;
  options.domain = config.domain;
  options.profiles_file = config.profiles;
  options.name = "chorus-dashboard";
  chorus::monitor::DomainObserver observer(options);
  namespace t = chorus::dds::topics;
  observer.subscribe(t::kActorStatus, true, [&](const nlohmann::json& d, const chorus::monitor::SampleMeta&) {
    model.on_actor(d, seconds_now());
  });
  observer.subscribe(t::kLearnerStatus, true, [&](const nlohmann::json& d, const chorus::monitor::SampleMeta&) {
    model.on_learner(d, seconds_now());
  });

  httplib::Server server;
  add_routes(server, model, chartjs);
  const int port = config.port == 0 ? server.bind_to_any_port(config.host) : config.port;
  if (port < 0 || (config.port != 0 && !server.bind_to_port(config.host, config.port)))
    throw chorus::InputError("cannot listen on " + config.host + ":" + std::to_string(config.port));
  std::thread http([&] { server.listen_after_bind(); });
  std::printf("chorus-dashboard: serving http://%s:%d/ (domain %d)\n", config.host.c_str(), port, config.domain);
  std::fflush(stdout);

  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  std::fprintf(stderr, "chorus-dashboard: stopping (signal %d)\n", signal_number);
  server.stop();
  http.join();
  observer.close();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  DashboardConfig config;
  config.profiles = chorus::dds::default_profiles_file();
  CLI::App app{"chorus-dashboard: a live web page of a running chorus system (curves and status).", "chorus-dashboard"};
  app.add_option("--domain", config.domain, "DDS domain id, 0..232")->capture_default_str();
  app.add_option("--profiles", config.profiles, "Fast DDS XML profiles file")->capture_default_str();
  app.add_option("--host", config.host, "address to listen on")->capture_default_str();
  app.add_option("--port", config.port, "TCP port, 0 = any free one (printed)")->capture_default_str();
  app.add_option("--chartjs", config.chartjs, "Chart.js file to serve")->capture_default_str();
  return chorus::run_cli(app, argc, argv, [&] {
    validate(config);
    return serve(config);
  });
}
