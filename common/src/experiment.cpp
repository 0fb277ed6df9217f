#include "chorus/experiment.hpp"

#include "chorus/config_fields.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "chorus/actor.hpp"
#include "chorus/cadence.hpp"
#include "chorus/learner_settings.hpp"
#ifdef CHORUS_HAVE_BULLET
#include "chorus/crawler.hpp"
#endif
#include "chorus/random.hpp"
#include "chorus/version.hpp"

namespace chorus {

Method Method::parse(const std::string& name, std::uint64_t switch_every, double lag_weight,
                     const std::string& lag_signal) {
  const BehaviorSchedule switching = BehaviorSchedule::parse("switching", switch_every, lag_weight, lag_signal);
  if (name == "switching") return {name, switching, LearnerMode::kOffPolicy};
  if (name == "fixed") return {name, BehaviorSchedule::parse("fixed", switch_every), LearnerMode::kOffPolicy};
  if (name == "onpolicy") return {name, switching, LearnerMode::kOnPolicy, false};
  if (name == "onpolicy-widened") return {name, switching, LearnerMode::kOnPolicy};
  throw InputError("unknown method '" + name + "' (expected switching, fixed, onpolicy or onpolicy-widened)");
}

void ExperimentConfig::validate() const {
  check_fields(*this);
  if (methods.empty())
    throw InputError("no methods given (expected a list of switching, fixed, onpolicy, onpolicy-widened)");
  for (const auto& m : methods) Method::parse(m, switch_every, lag_weight, lag_signal);
  if (record_steps > 0 && env.env != "crawler")
    throw InputError("--record-steps is for the crawler (env is '" + env.env + "')");
  spread.validate();
  for (const std::string& text : stream_csv) {
    // digits only, as streams_trial writes the index back (so "07" would match no trial)
    const bool digits = !text.empty() && text.size() <= 18 && text.find_first_not_of("0123456789") == std::string::npos;
    if (!digits || std::to_string(std::stoull(text)) != text || std::stoull(text) >= trials)
      throw InputError("--stream-csv '" + text + "' is not a trial index (expected 0 to " + std::to_string(trials - 1) +
                       ")");
  }
  learner.validate();
  for (const auto& entry : task_learner) entry.second.validate();
}

bool ExperimentConfig::streams_trial(std::uint64_t trial) const {
  return std::find(stream_csv.begin(), stream_csv.end(), std::to_string(trial)) != stream_csv.end();
}

void ExperimentConfig::resolve_preset(const std::string& preset,
                                      const std::vector<std::pair<std::string, std::string>>& given,
                                      const std::vector<TaskSetting>& task_settings,
                                      const std::vector<std::string>& spread_given) {
  const std::string config_text = load_env_config(env);
  const std::string scope = preset_scope(env.env, config_text);  // "crawler/grid": the values for its features
  apply_preset_spread(spread, scope, preset, spread_given);
  learner = resolve_learner_options(scope, preset, given, "", task_settings);
  task_learner = resolve_task_options(scope, preset, given, task_settings, env_shape(env.env, config_text).reward_names);
}

const LearnerOptions& ExperimentConfig::learner_for(const std::string& task) const {
  const auto own = task_learner.find(task);
  return own == task_learner.end() ? learner : own->second;
}

CurveWriter::CurveWriter(const std::string& path) : out_(path, std::ios::trunc), path_(path) {
  if (!out_) throw InputError(path + ": cannot open for writing");
  out_ << "method,trial,step,task,metric,value\n";
  out_.flush();
}

void CurveWriter::write(const CurveRow& row) {
  char value[32];
  std::snprintf(value, sizeof value, "%.17g", row.value);
  out_ << row.method << ',' << row.trial << ',' << row.step << ',' << row.task << ',' << row.metric << ',' << value
       << '\n';
}

void CurveWriter::flush() {
  out_.flush();
  if (!out_) throw std::runtime_error(path_ + ": write failed");
}

namespace {

/// One trial's shared stream as CSV (--stream-csv): a row per step as the learners take it.
class StreamCsv {
 public:
  /// Opens `path` and writes the header for environment shape `shape`; throws InputError.
  StreamCsv(const std::string& path, const EnvShape& shape) : out_(path, std::ios::trunc), path_(path), shape_(shape) {
    if (!out_) throw InputError(path + ": cannot open for writing");
    out_ << "step,followed";
    for (std::size_t i = 0; i < shape.observation_dim; ++i) out_ << ",obs" << i;
    for (std::size_t i = 0; i < shape.action_dim; ++i) out_ << ",action" << i;
    out_ << ",behavior_prob";
    for (const std::string& task : shape.reward_names) out_ << ",reward_" << task;
    out_ << '\n';
    out_.precision(9);
  }
  /// Appends the first step of `batch` as stream step `step`.
  void write(std::uint64_t step, const TransitionBatch& batch) {
    const std::int32_t followed = batch.behavior_policy[0];
    out_ << step << ',' << (followed < 0 ? std::string("initial") : shape_.reward_names.at(static_cast<std::size_t>(followed)));
    for (std::size_t i = 0; i < shape_.observation_dim; ++i) out_ << ',' << batch.observation(0)[i];
    for (std::size_t i = 0; i < shape_.action_dim; ++i) out_ << ',' << batch.action(0)[i];
    out_ << ',' << batch.behavior_prob[0];
    for (std::size_t k = 0; k < shape_.reward_names.size(); ++k) out_ << ',' << batch.reward(0)[k];
    out_ << '\n';
  }
  /// Flushes; throws when a write failed.
  void close() {
    out_.flush();
    if (!out_) throw std::runtime_error(path_ + ": write failed");
  }

 private:
  std::ofstream out_;
  std::string path_;
  EnvShape shape_;
};

/// The --stream-csv writer of `trial` of `method`, or none.
std::unique_ptr<StreamCsv> stream_writer(const ExperimentConfig& config, const Method& method, std::uint64_t trial,
                                         const EnvShape& shape) {
  if (!config.streams_trial(trial)) return nullptr;
  const std::string name = "stream_" + method.name + "_trial" + std::to_string(trial) + ".csv";
  return std::make_unique<StreamCsv>((std::filesystem::path(config.out_dir) / name).string(), shape);
}

}  // namespace

TrialResult run_trial(const ExperimentConfig& config, const Method& method, std::uint64_t trial,
                      const std::function<void(const CurveRow&)>& on_row) {
  const std::string config_text = load_env_config(config.env);
  const std::string& env_name = config.env.env;
  const std::unique_ptr<Policy> policy = make_policy(env_name, config_text);
  BehaviorActor actor(make_environment(env_name, config_text, stream_seed(config.seed, trial, Stream::kEnvironment)),
                      *policy, method.behavior, stream_seed(config.seed, trial, Stream::kActor));
  const EnvShape shape = actor.shape();
  const std::size_t tasks = shape.reward_names.size();

  std::vector<Learner> learners;
  learners.reserve(tasks);
  for (std::size_t k = 0; k < tasks; ++k) {
    LearnerOptions options = config.learner_for(shape.reward_names[k]);
    options.mode = method.mode;
    learners.emplace_back(*policy, k, tasks, options);
    // In process the behavior follows each learner's live θ (its storage never moves).
    actor.set_params(k, learners[k].live_params(), 0);
  }
  EvalOptions eval = config.eval;
  eval.seed = stream_seed(config.seed, trial, Stream::kEvaluation);
  const std::unique_ptr<Evaluator> evaluator = make_evaluator(env_name, config_text, *policy, eval);

  auto evaluate_all = [&](std::uint64_t step) {
    for (std::size_t k = 0; k < tasks; ++k)
      on_row({method.name, trial, step, shape.reward_names[k], evaluator->metric(),
              evaluator->evaluate(k, learners[k].theta().data())});
  };
  TransitionBatch batch;
  std::uint64_t learned = 0;  // steps every learner has taken
  CadenceHooks hooks;
  const std::unique_ptr<StreamCsv> stream = stream_writer(config, method, trial, shape);
  hooks.learn = [&](std::size_t, std::size_t) {
    if (stream) stream->write(learned, batch);
    for (Learner& learner : learners)
      learner.step(batch.observation(0), batch.action(0), batch.behavior_prob[0], batch.reward(0),
                   batch.behavior_policy[0]);
    ++learned;
  };
  hooks.position = [&] { return learned; };
  hooks.evaluate = evaluate_all;
  // The same cadence as chorus-learner's (the actor shares θ in process: nothing to publish).
  LearnerCadence cadence(config.eval_every, LearnerCadence::kNever, hooks);
  cadence.begin(StreamId{}, 0);
  if (method.widened) actor.widen_behavior(config.spread.spread(), config.spread.from);
  for (std::uint64_t t = 0; t < config.steps; ++t) {
    actor.begin_batch(batch);
    // The actor reads each learner's θ storage directly; bring it up to date where it looks.
    const double* obs = actor.environment().observation();
    for (const Learner& learner : learners) learner.sync_params_at(obs);
    actor.step(batch);
    cadence.feed(StreamId{}, t, 1);
  }
  cadence.finish();
  if (stream) stream->close();

  TrialResult result;
  for (const Learner& learner : learners) {
    result.final_theta.push_back(learner.theta());
    result.counters.push_back(learner.counters());
  }
  return result;
}

std::string config_json(const ExperimentConfig& config) {
  nlohmann::json j = fields_json(config);
  if (config.env.env == "maze" && config.env.maze_file.empty()) j["maze"] = default_maze_path();
  j["gamma"] = config.learner.gamma;
  j["alpha"] = config.learner.alpha;
  j["baseline"] = to_string(config.learner.baseline);
  j["baseline_value"] = config.learner.baseline_value;
  j["baseline_rate"] = config.learner.baseline_rate;
  j["truncate"] = config.learner.truncate;
  j["step"] = to_string(config.learner.step);
  j["variant"] = config.learner.describe();
  j["preset"] = config.learner.preset;
  j["learner_settings"] = settings_json(config.learner);
  for (const auto& [task, options] : config.task_learner) j["task_learner_settings"][task] = settings_json(options);
  return j.dump(2);
}

namespace {

void write_text(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path temp = path.string() + ".tmp";
  {
    std::ofstream out(temp, std::ios::trunc);
    out << text << '\n';
    if (!out.flush()) throw std::runtime_error(temp.string() + ": write failed");
  }
  std::filesystem::rename(temp, path);
}

nlohmann::json summarize(const std::vector<CurveRow>& rows) {
  struct Stats {
    double sum = 0, sum_sq = 0;
    std::uint64_t n = 0;
    std::string metric;
  };
  std::map<std::tuple<std::string, std::string, std::uint64_t>, Stats> groups;
  for (const CurveRow& r : rows) {
    Stats& s = groups[{r.method, r.task, r.step}];
    s.sum += r.value;
    s.sum_sq += r.value * r.value;
    ++s.n;
    s.metric = r.metric;
  }
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [key, s] : groups) {
    const double mean = s.sum / static_cast<double>(s.n);
    const double var =
        s.n > 1 ? std::max(0.0, (s.sum_sq - static_cast<double>(s.n) * mean * mean) / static_cast<double>(s.n - 1)) : 0.0;
    out.push_back({{"method", std::get<0>(key)},
                   {"task", std::get<1>(key)},
                   {"step", std::get<2>(key)},
                   {"metric", s.metric},
                   {"mean", mean},
                   {"std", std::sqrt(var)},
                   {"trials", s.n}});
  }
  return out;
}

}  // namespace

namespace {

/// One trial of one method.
struct Job {
  Method method;
  std::uint64_t trial;
};

/// Every trial of every method, in the order of curves.csv.
std::vector<Job> make_jobs(const ExperimentConfig& config) {
  std::vector<Job> jobs;
  for (const auto& name : config.methods)
    for (std::uint64_t trial = 0; trial < config.trials; ++trial)
      jobs.push_back({Method::parse(name, config.switch_every, config.lag_weight, config.lag_signal), trial});
  return jobs;
}

/// Runs `jobs` on config.jobs threads, rows to `writer` per finished trial; the rows, and each
/// job's result in `results`. Rethrows the first failure.
std::vector<CurveRow> run_jobs(const ExperimentConfig& config, const std::vector<Job>& jobs, CurveWriter& writer,
                               std::vector<TrialResult>& results,
                               const std::function<void(std::uint64_t, std::uint64_t)>& on_progress) {
  const std::uint64_t total_steps = config.steps * jobs.size();
  results.assign(jobs.size(), TrialResult{});
  std::vector<CurveRow> all_rows;
  std::mutex mutex;
  std::atomic<std::size_t> next_job{0};
  std::atomic<std::uint64_t> done_steps{0};
  std::exception_ptr failure;
  auto worker = [&] {
    for (std::size_t i = next_job++; i < jobs.size(); i = next_job++) {
      try {
        std::vector<CurveRow> rows;
        std::uint64_t reported = 0;
        TrialResult result = run_trial(config, jobs[i].method, jobs[i].trial, [&](const CurveRow& row) {
          rows.push_back(row);
          if (row.step > reported) {
            done_steps += row.step - reported;
            reported = row.step;
            on_progress(done_steps.load(), total_steps);
          }
        });
        const std::lock_guard<std::mutex> lock(mutex);
        for (const CurveRow& row : rows) writer.write(row);
        writer.flush();
        all_rows.insert(all_rows.end(), rows.begin(), rows.end());
        results[i] = std::move(result);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        next_job = jobs.size();
      }
    }
  };
  std::vector<std::thread> threads;
  const unsigned workers = std::min<unsigned>(config.jobs, static_cast<unsigned>(jobs.size()));
  for (unsigned w = 1; w < workers; ++w) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  return all_rows;
}

/// The best value each task's metric can reach (null where unknown): summary.json "best_possible".
nlohmann::json best_possible_json(const ExperimentConfig& config) {
  const std::string text = load_env_config(config.env);
  const std::unique_ptr<Policy> policy = make_policy(config.env.env, text);
  const std::unique_ptr<Environment> env = make_environment(config.env.env, text, 0);
  const std::unique_ptr<Evaluator> evaluator = make_evaluator(config.env.env, text, *policy, config.eval);
  nlohmann::json best = nlohmann::json::object();
  for (std::size_t k = 0; k < env->shape().reward_names.size(); ++k) {
    const double value = evaluator->best_possible(k);
    best[env->shape().reward_names[k]] = std::isnan(value) ? nlohmann::json() : nlohmann::json(value);
  }
  return best;
}

/// Each trial's final θ per task: final_params.json.
nlohmann::json final_params_json(const std::vector<Job>& jobs, const std::vector<TrialResult>& results) {
  nlohmann::json final_params = {{"chorus_version", version_json()}};  // beside one entry per method
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    nlohmann::json tasks = nlohmann::json::array();
    for (std::size_t k = 0; k < results[i].final_theta.size(); ++k)
      tasks.push_back({{"task", k},
                       {"theta", results[i].final_theta[k]},
                       {"steps_trained", results[i].counters[k].steps_trained},
                       {"trace_resets", results[i].counters[k].trace_resets}});
    final_params[jobs[i].method.name][std::to_string(jobs[i].trial)] = tasks;
  }
  return final_params;
}

#ifdef CHORUS_HAVE_BULLET
/// Crawler: a rollout of every final policy (trial 0's poses to DIR/poses_*.csv).
nlohmann::json final_rollouts_json(const ExperimentConfig& config, const std::filesystem::path& dir,
                                   const std::vector<Job>& jobs, const std::vector<TrialResult>& results) {
  const std::string text = load_env_config(config.env);
  const std::unique_ptr<Policy> policy = make_policy(config.env.env, text);
  const std::unique_ptr<Environment> env = make_environment(config.env.env, text, 0);
  nlohmann::json rollouts = nlohmann::json::array();
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    for (std::size_t k = 0; k < results[i].final_theta.size(); ++k) {
      const std::string& task = env->shape().reward_names[k];
      const std::uint64_t seed = stream_seed(config.seed, jobs[i].trial, Stream::kEvaluation);
      const std::string csv =
          jobs[i].trial == 0 ? (dir / ("poses_" + jobs[i].method.name + "_trial0_" + task + ".csv")).string() : "";
      const RolloutResult r =
          record_crawler_rollout(text, *policy, results[i].final_theta[k].data(), config.record_steps, seed, csv);
      rollouts.push_back({{"method", jobs[i].method.name},
                          {"trial", jobs[i].trial},
                          {"task", task},
                          {"steps", config.record_steps},
                          {"distance_m", r.distance},
                          {"sim_time_s", r.sim_time},
                          {"speed_m_per_s", r.sim_time > 0 ? r.distance / r.sim_time : 0.0}});
    }
  }
  return rollouts;
}
#endif

}  // namespace

std::vector<CurveRow> run_experiment(const ExperimentConfig& config,
                                     const std::function<void(std::uint64_t, std::uint64_t)>& on_progress) {
  config.validate();
  load_env_config(config.env);  // fail before creating anything
  const std::filesystem::path dir(config.out_dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(config.out_dir + ": cannot create the output directory (" + ec.message() + ")");
  CurveWriter writer((dir / "curves.csv").string());
  const std::vector<Job> jobs = make_jobs(config);
  std::vector<TrialResult> results;
  const std::vector<CurveRow> all_rows = run_jobs(config, jobs, writer, results, on_progress);

  nlohmann::json summary;
  summary["chorus_version"] = version_json();
  summary["config"] = nlohmann::json::parse(config_json(config));
  summary["results"] = summarize(all_rows);
  summary["best_possible"] = best_possible_json(config);
#ifdef CHORUS_HAVE_BULLET
  if (config.record_steps > 0) summary["final_rollouts"] = final_rollouts_json(config, dir, jobs, results);
#endif
  write_text(dir / "summary.json", summary.dump(2));
  write_text(dir / "final_params.json", final_params_json(jobs, results).dump());
  return all_rows;
}

}  // namespace chorus
