#pragma once
#include <cstdint>
#include <functional>
#include <fstream>
#include <string>
#include <vector>

#include "chorus/learner.hpp"
#include "chorus/registry.hpp"
#include "chorus/schedule.hpp"

namespace chorus {

/// A way of learning all tasks from one stream (paper Figure 3's three curves).
struct Method {
  std::string name;            ///< "switching", "fixed" or "onpolicy"
  BehaviorSchedule behavior;   ///< actor schedule
  LearnerMode mode;            ///< learner mode of every task
  /// Parses a method name; throws InputError for an unknown one. `lag_weight` and
  /// `lag_signal` are the switching schedule's (BehaviorSchedule), shared by switching and onpolicy.
  static Method parse(const std::string& name, std::uint64_t switch_every, double lag_weight = 0.0,
                      const std::string& lag_signal = "reward");
};

/// Configuration of chorus-experiment.
struct ExperimentConfig {
  EnvOptions env;
  std::vector<std::string> methods{"switching", "fixed", "onpolicy"};
  std::uint64_t steps = 100000;     ///< actor steps per trial
  std::uint64_t trials = 10;
  std::uint64_t eval_every = 1000;  ///< evaluate every task's policy every this many steps
  std::uint64_t seed = 1;
  std::uint64_t switch_every = 500;
  double lag_weight = 0.0;          ///< share of switching slots drawn by lag, [0, 1]
  std::string lag_signal = "reward";  ///< what measures a task's lag: "reward" or "policy"
  LearnerOptions learner;
  EvalOptions eval;
  std::string out_dir = "out";
  unsigned jobs = 1;                ///< trials run in parallel threads (results do not depend on it)
  std::uint64_t record_steps = 0;   ///< crawler: > 0 rolls out every final policy this many steps
                                    ///< (speed in summary.json; trial 0's poses to DIR/poses_*.csv)

  /// Throws InputError naming the first bad value.
  void validate() const;
};

/// One evaluation: a row of curves.csv.
struct CurveRow {
  std::string method;
  std::uint64_t trial;
  std::uint64_t step;
  std::string task;
  std::string metric;
  double value;
};

/// Writes curves.csv: the header `method,trial,step,task,metric,value`, then rows (flushed
/// per evaluation so a crash loses nothing written so far).
class CurveWriter {
 public:
  /// Opens (truncates) `path`; throws InputError when it cannot be written.
  explicit CurveWriter(const std::string& path);
  /// Appends one row.
  void write(const CurveRow& row);
  /// Flushes to disk.
  void flush();

 private:
  std::ofstream out_;
  std::string path_;
};

/// Final state of one trial of one method.
struct TrialResult {
  std::vector<std::vector<double>> final_theta;  ///< per task
  std::vector<LearnerCounters> counters;         ///< per task
};

/// Runs one trial of `method` in process: one BehaviorActor, one Learner per task, the
/// evaluator every eval_every steps (and at step 0); each evaluation goes to `on_row`.
TrialResult run_trial(const ExperimentConfig& config, const Method& method, std::uint64_t trial,
                      const std::function<void(const CurveRow&)>& on_row);

/// The configuration as JSON (what --dump-config prints and summary.json holds).
std::string config_json(const ExperimentConfig& config);

/// Runs every method and trial, writes DIR/curves.csv, DIR/summary.json (config, then mean
/// and sample standard deviation over trials per method/task/step) and DIR/final_params.json
/// (each trial's final θ per task), and for the crawler with record_steps > 0 a rollout of
/// every final policy (summary.json "final_rollouts"; trial 0's poses as
/// DIR/poses_METHOD_trial0_TASK.csv for tools/render-crawler); reports progress through
/// `on_progress(done_steps, total_steps)` (from worker threads). Returns the rows.
std::vector<CurveRow> run_experiment(const ExperimentConfig& config,
                                     const std::function<void(std::uint64_t, std::uint64_t)>& on_progress);

}  // namespace chorus
