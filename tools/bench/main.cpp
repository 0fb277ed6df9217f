#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench_learner.hpp"
#include "chorus/app/support.hpp"
#include "chorus/cli_options.hpp"
#include "load_average.hpp"
#ifdef CHORUS_BENCH_WITH_DDS
#include <unistd.h>

#include <filesystem>

#include "bench_fleet.hpp"
#include "bench_latency.hpp"
#include "bench_record.hpp"
#include "bench_replay.hpp"
#include "bench_tasks.hpp"
#include "bench_transport.hpp"
#include "child_process.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/maze.hpp"
#endif
#ifdef CHORUS_HAVE_BULLET
#include <chrono>

#include "chorus/crawler.hpp"
#endif

namespace {

/// Every case this build has, in the order "all" runs them.
std::vector<std::string> supported_cases() {
  std::vector<std::string> cases{"learner"};
#ifdef CHORUS_BENCH_WITH_DDS
  cases.push_back("transport");
  cases.push_back("latency");
  cases.push_back("replay");
  cases.push_back("task_scaling");
  cases.push_back("record");
  cases.push_back("fleet");
#endif
#ifdef CHORUS_HAVE_BULLET
  cases.push_back("crawler");
#endif
  return cases;
}

using chorus::app::join;

/// Parses a comma-separated list of integers in [low, high]; InputError names `flag`.
std::vector<long> parse_list(const std::string& flag, const std::string& text, long low, long high) {
  std::vector<long> values;
  for (const std::string& item : chorus::split_commas(text)) {
    const std::optional<long> v = chorus::parse_whole_integer(item);
    if (!v || *v < low || *v > high)
      throw chorus::InputError(flag + " '" + text + "': '" + item + "' is not an integer in " + std::to_string(low) +
                               ".." + std::to_string(high));
    values.push_back(*v);
  }
  if (values.empty()) throw chorus::InputError(flag + " '" + text + "' names no value");
  return values;
}

/// The transport rows as a Markdown table.
void print_transport_table(const nlohmann::json& rows) {
  std::printf("\n| learners | batch | data sharing | to every learner (transitions/s) | in process (transitions/s) | "
              "ratio | actor CPU ns/transition | actor in write() | load |\n|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    if (r.contains("error")) {
      std::printf("| %d | %d | %s | failed | | | | | |\n", r["learners"].get<int>(), r["batch"].get<int>(),
                  r["data_sharing"].get<bool>() ? "on" : "off");
      continue;
    }
    std::printf("| %d | %d | %s | %.0f | %.0f | %.2f | %.0f | %.0f%% | %.2f |\n", r["learners"].get<int>(),
                r["batch"].get<int>(), r["data_sharing"].get<bool>() ? "on" : "off",
                r["transitions_per_s_per_learner"].get<double>(),
                r["inproc_transitions_per_s"].get<double>(), r["ratio"].get<double>(),
                r["actor_cpu_ns_per_transition"].get<double>(), 100 * r["actor_blocked_fraction"].get<double>(),
                r["load_average"].get<double>());
  }
}

/// The task_scaling rows as a Markdown table.
void print_task_scaling_table(const nlohmann::json& rows) {
  std::printf("\n| tasks | updates/s total | per task | single learner updates/s | ratio | as a backlog: updates/s "
              "total | ratio | load |\n|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows)
    std::printf("| %d | %.0f | %.0f | %.0f | %.2f | %.0f | %.2f | %.2f |\n", r["tasks"].get<int>(),
                r["updates_per_s_total"].get<double>(),
                r["updates_per_s_total"].get<double>() / r["tasks"].get<double>(),
                r["single_learner_updates_per_s"].get<double>(), r["ratio"].get<double>(),
                r["grouped_updates_per_s_total"].get<double>(), r["grouped_ratio"].get<double>(),
                r["load_average"].get<double>());
}

/// The record rows as a Markdown table.
void print_record_table(const nlohmann::json& rows) {
  std::printf("\n| learners | recorder | actor steps/s | ratio | recorder transitions/s | B/step | compression | "
              "largest lag (steps) | load |\n|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    const std::string recorder = r["recorder"].get<std::string>().empty() ? "none" : r["recorder"].get<std::string>();
    if (r.contains("error")) {
      std::printf("| %d | %s | failed | | | | | | |\n", r["learners"].get<int>(), recorder.c_str());
      continue;
    }
    std::printf("| %d | %s | %.0f | %.2f | %.0f | %.2f | %.1fx | %llu | %.2f |\n", r["learners"].get<int>(),
                recorder.c_str(), r["actor_steps_per_s"].get<double>(), r["actor_ratio_to_no_recorder"].get<double>(),
                r["recorder_transitions_per_s"].get<double>(), r["recorder_bytes_per_step"].get<double>(),
                r["recorder_compression_ratio"].get<double>(), r["recorder_max_lag_steps"].get<unsigned long long>(),
                r["load_average"].get<double>());
  }
}

/// The record_inprocess rows as a Markdown table.
void print_record_inprocess_table(const nlohmann::json& rows) {
  std::printf("\n| in process: compression | writer | transitions/s | MB/s written | MB/s of CDR | B/step | "
              "compression | load |\n|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows)
    std::printf("| %s | %s | %.0f | %.1f | %.1f | %.2f | %.1fx | %.2f |\n", r["compression"].get<std::string>().c_str(),
                r["writer_thread"].get<bool>() ? "thread" : "inline", r["transitions_per_s"].get<double>(),
                r["disk_mb_per_s"].get<double>(), r["cdr_mb_per_s"].get<double>(), r["bytes_per_step"].get<double>(),
                r["compression_ratio"].get<double>(), r["load_average"].get<double>());
}

/// The fleet rows as a Markdown table.
void print_fleet_table(const nlohmann::json& rows) {
  std::printf("\n| actors K | learners N | transitions/s per learner | in process | ratio | actors steps/s in all "
              "| load |\n|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    if (r.contains("error")) {
      std::printf("| %d | %d | failed | | | | %.2f |\n", r["actors"].get<int>(), r["learners"].get<int>(),
                  r["load_average"].get<double>());
      continue;
    }
    std::printf("| %d | %d | %.0f | %.0f | %.2f | %.0f | %.2f |\n", r["actors"].get<int>(), r["learners"].get<int>(),
                r["transitions_per_s_per_learner"].get<double>(), r["inproc_transitions_per_s"].get<double>(),
                r["ratio"].get<double>(), r["actor_steps_per_s_total"].get<double>(), r["load_average"].get<double>());
  }
}

/// Markdown tables of the transport and latency results (what docs/performance.md shows).
void print_tables(const nlohmann::json& out) {
  if (out.contains("transport")) print_transport_table(out["transport"]);
  if (out.contains("task_scaling")) print_task_scaling_table(out["task_scaling"]);
  if (out.contains("record")) print_record_table(out["record"]);
  if (out.contains("record_inprocess")) print_record_inprocess_table(out["record_inprocess"]);
  if (out.contains("fleet")) print_fleet_table(out["fleet"]);
  bool header = false;
  for (const char* key : {"latency_shm_ms", "latency_udp_ms"}) {
    if (!out.contains(key)) continue;
    if (!header)
      std::printf("\n| parameter latency | median ms | p99 ms | max ms | received back: median / p99 ms | one "
                  "transition: median / p99 ms | versions | load |\n|---|---|---|---|---|---|---|---|\n");
    header = true;
    const auto& r = out[key];
    std::printf("| %s | %.3f | %.3f | %.3f | %.3f / %.3f | %.3f / %.3f | %d | %.2f |\n",
                r["transport"].get<std::string>().c_str(), r["median"].get<double>(), r["p99"].get<double>(),
                r["max"].get<double>(), r["received_median"].get<double>(), r["received_p99"].get<double>(),
                r["delivery_median"].get<double>(), r["delivery_p99"].get<double>(), r["count"].get<int>(),
                r["load_average"].get<double>());
  }
}

/// Every flag of chorus-bench.
struct BenchFlags {
  std::string cases = "all";
  std::string json_path;
  std::size_t steps = 2000000;
  int repeats = 5;
  std::size_t crawler_steps = 4000;
#ifdef CHORUS_BENCH_WITH_DDS
  chorus::bench::ProcessBenchOptions processes;
  std::string udp_profiles;
  std::string transport_learners = "1,2,4,8";
  std::string transport_batches = "1,16,64,256";
  std::string transport_data_sharing = "off,auto";
  chorus::bench::LatencyOptions latency;
  std::string latency_probe;
  std::string task_scaling_tasks = "1,4,16,64,256";
  std::size_t task_scaling_steps = 20000;
  std::size_t task_scaling_batch = 64;
  int record_learners = 4;
  std::uint32_t record_batch = 256;
  std::string fleet_actors = "1,2,4";
  int fleet_learners = 4;
  std::uint32_t fleet_batch = 100;
#endif
};

void add_flags(CLI::App& app, BenchFlags& f) {
  app.add_option("--cases", f.cases, "comma-separated: all | " + join(supported_cases()))->capture_default_str();
  app.add_option("--crawler-steps", f.crawler_steps, "crawler: environment steps per timed run (learner: 50x)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--steps", f.steps, "learner: updates per timed run")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--repeats", f.repeats, "timed runs per measurement (best kept)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--json", f.json_path, "also write the results as JSON to this file");
}

#ifdef CHORUS_BENCH_WITH_DDS
void add_process_flags(CLI::App& app, BenchFlags& f) {
  chorus::bench::ProcessBenchOptions& processes = f.processes;
  processes.bin_dir = chorus::app::executable_dir();
  processes.profiles = chorus::dds::default_profiles_file();
  f.udp_profiles = std::filesystem::path(processes.profiles).parent_path().string() + "/chorus-udp.xml";
  processes.work_dir = "/tmp/chorus-bench-" + std::to_string(::getpid());
  app.add_option("--latency-probe", f.latency_probe, "internal: run one latency transport in this process")
      ->group("")
      ->check(CLI::IsMember({"shm", "udp"}));
  app.add_option("--transport-learners", f.transport_learners, "transport: learner process counts")
      ->capture_default_str();
  app.add_option("--transport-batches", f.transport_batches, "transport: steps per TransitionBatch sample")
      ->capture_default_str();
  app.add_option("--transport-data-sharing", f.transport_data_sharing,
                 "transport: the processes' --data-sharing values, each measured for every N and batch")
      ->capture_default_str();
  app.add_option("--warmup", processes.warmup_s, "transport: seconds of stepping before the measured window")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 600.0));
  app.add_option("--seconds", processes.seconds, "transport: seconds of the measured window (also in process)")
      ->capture_default_str()
      ->check(CLI::Range(0.2, 3600.0));
  app.add_option("--record-learners", f.record_learners, "record: learner processes beside the recorder")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_option("--record-batch", f.record_batch, "record: steps per TransitionBatch sample")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--fleet-actors", f.fleet_actors, "fleet: actor process counts K, 1..16")->capture_default_str();
  app.add_option("--fleet-learners", f.fleet_learners, "fleet: learner processes N of the system")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_option("--fleet-batch", f.fleet_batch, "fleet: steps per TransitionBatch sample")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--latency-samples", f.latency.samples, "latency: parameter versions published per transport")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app.add_option("--latency-interval-ms", f.latency.interval_ms, "latency: milliseconds between publications")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 10000.0));
  app.add_option("--latency-rate", f.latency.rate, "latency: actor steps per second (batch 1)")
      ->capture_default_str()
      ->check(CLI::Range(10.0, 1000000.0));
  app.add_option("--domain-base", processes.domain_base, "first DDS domain id; each run takes the next one")
      ->capture_default_str()
      ->check(CLI::Range(0, chorus::dds::kMaxDomainId));
  app.add_option("--discovery-timeout", processes.discovery_timeout_s, "seconds for processes to match and start")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 600.0));
  app.add_option("--bin", processes.bin_dir, "directory of chorus-actor and chorus-learner")->capture_default_str();
  app.add_option("--profiles", processes.profiles, "Fast DDS profiles: transport and latency (shared memory)")
      ->capture_default_str();
  app.add_option("--udp-profiles", f.udp_profiles, "Fast DDS profiles of the UDP loopback latency")
      ->capture_default_str();
  app.add_option("--work", processes.work_dir, "directory for the child processes' logs (task_scaling: its mazes)")
      ->capture_default_str();
  app.add_option("--task-scaling-tasks", f.task_scaling_tasks, "task_scaling: goal task counts T, 1..961")
      ->capture_default_str();
  app.add_option("--task-scaling-steps", f.task_scaling_steps, "task_scaling: stream steps fed to the T learners")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{2}, std::size_t{100000000}));
  app.add_option("--task-scaling-batch", f.task_scaling_batch, "task_scaling: steps per batch")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{100000}));
}
#endif

/// The cases `text` names ("all": every case of this build); InputError for an unknown one.
std::vector<std::string> select_cases(const std::string& text) {
  const std::vector<std::string> known = supported_cases();
  std::vector<std::string> selected = chorus::split_commas(text);
  if (selected.size() == 1 && selected[0] == "all") selected = known;
  for (const std::string& name : selected)
    if (std::find(known.begin(), known.end(), name) == known.end())
      throw chorus::InputError("--cases: unknown case '" + name + "' (expected all or some of: " + join(known) + ")");
  return selected;
}

bool wanted(const std::vector<std::string>& selected, const char* name) {
  return std::find(selected.begin(), selected.end(), name) != selected.end();
}

void bench_learners(const BenchFlags& f, nlohmann::json& out) {
  out.update(chorus::bench::run_learner_cases(f.steps, f.crawler_steps, f.repeats));
}

#ifdef CHORUS_HAVE_BULLET
/// One timed crawler run of `steps` uniform random commands from the same seeds: the
/// environment (step) or, with `raw_count` > 0, its raw-Bullet reference (step_physics_only,
/// `raw_count` physics steps per command). Its seconds and physics steps.
std::pair<double, double> time_crawler(const chorus::CrawlerConfig& config, std::size_t steps,
                                       std::uint64_t raw_count) {
  chorus::CrawlerEnvironment env(config, 1);
  chorus::Rng rng(2);
  double action[2], rewards[2];
  const std::uint64_t physics_before = env.physics_steps();
  const auto start = chorus::app::Clock::now();
  for (std::size_t i = 0; i < steps; ++i) {
    action[0] = rng.uniform();
    action[1] = rng.uniform();
    if (raw_count > 0) env.step_physics_only(action, raw_count);
    else env.step(action, rewards);
  }
  return {chorus::app::seconds_since(start), static_cast<double>(env.physics_steps() - physics_before)};
}

/// The crawler environment against its raw-Bullet loop, alternating, best of --repeats each.
void bench_crawler(const BenchFlags& f, nlohmann::json& out) {
  chorus::EnvOptions crawler;
  crawler.env = "crawler";
  const chorus::CrawlerConfig config = chorus::CrawlerConfig::parse(chorus::load_env_config(crawler), "crawler");
  const double steps = static_cast<double>(f.crawler_steps);
  double env_seconds = std::numeric_limits<double>::infinity(), raw_rate = 0, substeps = 0;
  for (int r = 0; r < f.repeats; ++r) {
    const auto [seconds, physics] = time_crawler(config, f.crawler_steps, 0);
    env_seconds = std::min(env_seconds, seconds);
    substeps = physics / steps;
    const auto raw_count = static_cast<std::uint64_t>(std::max(1.0, std::round(substeps)));
    const auto [raw_seconds, raw_physics] = time_crawler(config, f.crawler_steps, raw_count);
    raw_rate = std::max(raw_rate, raw_physics / raw_seconds);
  }
  const double env_physics_rate = substeps * steps / env_seconds;
  std::printf("crawler: %.0f environment steps/s, %.1f physics substeps per step (%.0f substeps/s), uniform random commands\n",
              steps / env_seconds, substeps, env_physics_rate);
  std::printf("crawler raw Bullet (same world, stepSimulation alone, servos set once per command): %.0f physics "
              "steps/s; environment / raw %.2f (best of %d each)\n",
              raw_rate, env_physics_rate / raw_rate, f.repeats);
  out["crawler_env_steps_per_s"] = steps / env_seconds;
  out["crawler_substeps_per_step"] = substeps;
  out["crawler_raw_bullet_steps_per_s"] = raw_rate;
  out["crawler_raw_bullet_ratio"] = env_physics_rate / raw_rate;
}
#endif

#ifdef CHORUS_BENCH_WITH_DDS
/// Hands out the DDS domain ids of the process runs, from --domain-base on.
class DomainIds {
 public:
  explicit DomainIds(int base) : base_(base), next_(base) {}
  int take() {
    if (next_ > chorus::dds::kMaxDomainId)
      throw chorus::InputError("--domain-base " + std::to_string(base_) + ": the runs need domain ids past " +
                               std::to_string(chorus::dds::kMaxDomainId));
    return next_++;
  }

 private:
  int base_;
  int next_;
};

/// The transport and latency cases' lists and prerequisites, checked before anything runs.
struct ProcessPlan {
  std::vector<long> learner_counts, batch_sizes;
  std::vector<bool> data_sharing;  ///< per (N, batch): the runs, false = --data-sharing off
  std::vector<long> task_counts;   ///< task_scaling: T
  std::vector<long> fleet_actors;  ///< fleet: K
};

/// Parses --transport-data-sharing: a comma-separated list of "off" and "auto".
std::vector<bool> parse_data_sharing(const std::string& text) {
  std::vector<bool> modes;
  for (const std::string& item : chorus::split_commas(text)) {
    if (item != "off" && item != "auto")
      throw chorus::InputError("--transport-data-sharing '" + text + "': '" + item + "' (expected off or auto)");
    modes.push_back(item == "auto");
  }
  if (modes.empty()) throw chorus::InputError("--transport-data-sharing '" + text + "' names no value");
  return modes;
}

ProcessPlan plan_processes(const BenchFlags& f, const std::vector<std::string>& selected) {
  ProcessPlan plan;
  if (wanted(selected, "transport")) {
    plan.learner_counts = parse_list("--transport-learners", f.transport_learners, 1, 64);
    plan.batch_sizes = parse_list("--transport-batches", f.transport_batches, 1, 100000);
    plan.data_sharing = parse_data_sharing(f.transport_data_sharing);
  }
  if (wanted(selected, "task_scaling"))
    plan.task_counts = parse_list("--task-scaling-tasks", f.task_scaling_tasks, 1,
                                  static_cast<long>(chorus::kMaxOpenMazeTasks));
  if (wanted(selected, "fleet")) plan.fleet_actors = parse_list("--fleet-actors", f.fleet_actors, 1, 16);
  if (!wanted(selected, "transport") && !wanted(selected, "latency") && !wanted(selected, "record") &&
      !wanted(selected, "fleet"))
    return plan;
  const chorus::bench::ProcessBenchOptions& processes = f.processes;
  const long runs =
      static_cast<long>(plan.learner_counts.size() * plan.batch_sizes.size() * plan.data_sharing.size()) +
      (wanted(selected, "latency") ? 2 : 0) +
      (wanted(selected, "record") ? static_cast<long>(chorus::bench::record_runs(f.record_learners).size()) : 0) +
      static_cast<long>(plan.fleet_actors.size());
  if (processes.domain_base + runs - 1 > chorus::dds::kMaxDomainId)
    throw chorus::InputError("--domain-base " + std::to_string(processes.domain_base) + ": " + std::to_string(runs) +
                             " runs need domain ids up to " + std::to_string(processes.domain_base + runs - 1) +
                             " (expected at most " + std::to_string(chorus::dds::kMaxDomainId) + ")");
  if (!std::filesystem::is_regular_file(processes.profiles))
    throw chorus::InputError("--profiles '" + processes.profiles + "' is not a readable file");
  if (wanted(selected, "latency") && !std::filesystem::is_regular_file(f.udp_profiles))
    throw chorus::InputError("--udp-profiles '" + f.udp_profiles + "' is not a readable file");
  for (const char* exe : {"chorus-actor", "chorus-learner", "chorus-record"})
    if (::access((processes.bin_dir + "/" + exe).c_str(), X_OK) != 0)
      throw chorus::InputError("--bin '" + processes.bin_dir + "' has no executable " + exe);
  return plan;
}

nlohmann::json transport_json(const chorus::bench::TransportResult& r) {
  if (!r.error.empty())
    return {{"learners", r.learners}, {"batch", r.batch}, {"data_sharing", r.data_sharing},
            {"domain", r.domain},     {"error", r.error}, {"load_average", r.load_average}};
  return {{"learners", r.learners},
          {"batch", r.batch},
          {"data_sharing", r.data_sharing},
          {"learner_shared_bytes", r.learner_shared_bytes},
          {"transitions_per_s_per_learner", r.transitions_per_s_per_learner},
          {"fastest_learner_transitions_per_s", r.fastest_learner_transitions_per_s},
          {"actor_steps_per_s", r.actor_steps_per_s},
          {"inproc_transitions_per_s", r.inproc_transitions_per_s},
          {"ratio", r.ratio},
          {"actor_cpu_ns_per_transition", r.actor_cpu_ns_per_transition},
          {"actor_cpu_fraction", r.actor_cpu_fraction},
          {"actor_blocked_fraction", r.actor_blocked_fraction},
          {"window_s", r.window_s},
          {"domain", r.domain},
          {"load_average", r.load_average}};
}

void bench_transport(const BenchFlags& f, const ProcessPlan& plan, DomainIds& domains, nlohmann::json& out) {
  const chorus::bench::ProcessBenchOptions& processes = f.processes;
  std::filesystem::create_directories(processes.work_dir);
  std::printf("transport: maze, --behavior fixed --flow lossless, learner evaluation and publication off "
              "(once at start and end), %.1f s warm-up + %.1f s window; logs in %s\n",
              processes.warmup_s, processes.seconds, processes.work_dir.c_str());
  nlohmann::json rows = nlohmann::json::array();
  for (long n : plan.learner_counts)
    for (long b : plan.batch_sizes) {
      const auto batch = static_cast<std::uint32_t>(b);
      std::vector<chorus::bench::TransportResult> runs;
      for (const bool sharing : plan.data_sharing) {
        const int domain = domains.take();
        std::printf("transport N=%ld batch=%ld data sharing %s: running (domain %d, load %.2f)...\n", n, b,
                    sharing ? "auto" : "off", domain, chorus::bench::load_average_1min());
        std::fflush(stdout);
        try {
          runs.push_back(chorus::bench::run_transport(processes, static_cast<int>(n), batch, domain, sharing));
        } catch (const std::runtime_error& e) {  // recorded as a failed row; the other runs go on
          if (dynamic_cast<const chorus::bench::Interrupted*>(&e)) throw;
          chorus::bench::TransportResult failed;
          failed.learners = static_cast<int>(n);
          failed.batch = batch;
          failed.domain = domain;
          failed.data_sharing = sharing;
          failed.load_average = chorus::bench::load_average_1min();
          failed.error = e.what();
          runs.push_back(failed);
        }
      }
      // One in-process figure for the row's variants, measured right after them.
      const double inproc =
          chorus::bench::inprocess_transitions_per_s(static_cast<int>(n), batch, processes.warmup_s, processes.seconds);
      for (chorus::bench::TransportResult& r : runs) {
        if (!r.error.empty()) {
          std::printf("transport N=%d batch=%u data sharing %s: FAILED: %s\n", r.learners, r.batch,
                      r.data_sharing ? "on" : "off", r.error.c_str());
          rows.push_back(transport_json(r));
          continue;
        }
        r.inproc_transitions_per_s = inproc;
        r.ratio = r.transitions_per_s_per_learner / inproc;
        std::printf("transport N=%d batch=%u data sharing %s: %.0f transitions/s to every learner (fastest %.0f); in "
                    "process %.0f/s; ratio %.2f; actor %.0f ns CPU per transition (%.0f%% of a core, %.0f%% of the "
                    "time in write()); learner maps %.1f MB of data-sharing segments\n",
                    r.learners, r.batch, r.data_sharing ? "on" : "off", r.transitions_per_s_per_learner,
                    r.fastest_learner_transitions_per_s, r.inproc_transitions_per_s, r.ratio,
                    r.actor_cpu_ns_per_transition, 100 * r.actor_cpu_fraction, 100 * r.actor_blocked_fraction,
                    static_cast<double>(r.learner_shared_bytes) / 1e6);
        rows.push_back(transport_json(r));
      }
      std::fflush(stdout);
    }
  out["transport"] = rows;
}

void bench_latency(const BenchFlags& f, DomainIds& domains, nlohmann::json& out) {
  std::filesystem::create_directories(f.processes.work_dir);
  for (const char* transport : {"shm", "udp"}) {
    chorus::bench::ProcessBenchOptions o = f.processes;
    if (std::string(transport) == "udp") o.profiles = f.udp_profiles;
    const int domain = domains.take();
    std::printf("latency %s: %zu versions every %.1f ms, actor paced at %.0f steps/s, batch 1 (domain %d, "
                "load %.2f)...\n",
                transport, f.latency.samples, f.latency.interval_ms, f.latency.rate, domain,
                chorus::bench::load_average_1min());
    std::fflush(stdout);
    const chorus::bench::LatencyResult r = chorus::bench::run_latency_in_child(
        chorus::app::executable_dir() + "/chorus-bench", o, f.latency, transport, domain);
    std::printf("latency %s: parameters published -> first step using them written: median %.3f ms, p99 %.3f "
                "ms, max %.3f ms (%zu versions, %zu replaced unused); that step received back: median %.3f "
                "ms, p99 %.3f ms; one transition delivery: median %.3f ms, p99 %.3f ms\n",
                transport, r.median_ms, r.p99_ms, r.max_ms, r.count, r.missed, r.received_median_ms,
                r.received_p99_ms, r.delivery_median_ms, r.delivery_p99_ms);
    std::fflush(stdout);
    out[std::string("latency_") + transport + "_ms"] = chorus::bench::to_json(r);
  }
}

/// --latency-probe: one latency transport in this process (started by the latency case).
int run_latency_probe(const BenchFlags& f) {
  chorus::bench::install_interrupt_handler();
  try {
    const auto r = chorus::bench::run_latency(f.processes, f.latency, f.latency_probe, f.processes.domain_base);
    std::ofstream(f.json_path) << chorus::bench::to_json(r).dump(2) << '\n';
  } catch (const chorus::bench::Interrupted&) {
    return 130;
  }
  return 0;
}
#endif

/// Runs the selected cases into `out`; 130 when interrupted, else 0.
int run_cases(const BenchFlags& f, const std::vector<std::string>& selected, nlohmann::json& out) {
#ifdef CHORUS_BENCH_WITH_DDS
  const ProcessPlan plan = plan_processes(f, selected);
  chorus::bench::install_interrupt_handler();
  DomainIds domains(f.processes.domain_base);
  try {
#endif
    out["load_average_start"] = chorus::bench::load_average_1min();
    std::printf("chorus-bench: cases %s; load average %.2f at start\n", join(selected).c_str(),
                out["load_average_start"].get<double>());
    for (const std::string& name : selected) {
      if (name == "learner") bench_learners(f, out);
#ifdef CHORUS_HAVE_BULLET
      if (name == "crawler") bench_crawler(f, out);
#endif
#ifdef CHORUS_BENCH_WITH_DDS
      if (name == "transport") bench_transport(f, plan, domains, out);
      if (name == "latency") bench_latency(f, domains, out);
      if (name == "replay") out.update(chorus::bench::run_replay_case(f.steps, f.repeats, f.processes.work_dir));
      if (name == "task_scaling")
        out["task_scaling"] = chorus::bench::run_task_scaling(plan.task_counts, f.task_scaling_steps,
                                                              f.task_scaling_batch, f.repeats, f.processes.work_dir);
      if (name == "record")
        out.update(chorus::bench::run_record_case(f.processes, f.record_learners, f.record_batch,
                                                  [&domains] { return domains.take(); }));
      if (name == "fleet")
        out.update(chorus::bench::run_fleet_case(f.processes, plan.fleet_actors, f.fleet_learners, f.fleet_batch,
                                                 [&domains] { return domains.take(); }));
#endif
    }
#ifdef CHORUS_BENCH_WITH_DDS
  } catch (const chorus::bench::Interrupted&) {
    std::fprintf(stderr, "chorus-bench: interrupted; its processes were stopped\n");
    return 130;
  }
#endif
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  BenchFlags flags;
  CLI::App app{"chorus benchmarks, each case measured side by side in one run.", "chorus-bench"};
  add_flags(app, flags);
#ifdef CHORUS_BENCH_WITH_DDS
  add_process_flags(app, flags);
#endif
  return chorus::run_cli(app, argc, argv, [&] {
#ifdef CHORUS_BENCH_WITH_DDS
    if (!flags.latency_probe.empty()) return run_latency_probe(flags);
#endif
    const std::vector<std::string> selected = select_cases(flags.cases);
    nlohmann::json out;
    if (const int code = run_cases(flags, selected, out)) return code;
    out["load_average_end"] = chorus::bench::load_average_1min();
    print_tables(out);
    std::printf("load average %.2f at the end\n", out["load_average_end"].get<double>());
    if (!flags.json_path.empty()) {
      std::ofstream file(flags.json_path);
      file << out.dump(2) << '\n';
      if (!file) throw chorus::InputError(flags.json_path + ": cannot write");
    }
    return 0;
  });
}
