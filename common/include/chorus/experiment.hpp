#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <fstream>
#include <string>
#include <vector>

#include "chorus/actor.hpp"
#include "chorus/config_fields.hpp"
#include "chorus/learner.hpp"
#include "chorus/learner_settings.hpp"
#include "chorus/registry.hpp"
#include "chorus/schedule.hpp"

namespace chorus {

/// A way of learning all tasks from one stream (paper Figure 3's three curves).
struct Method {
  std::string name;            ///< "switching", "fixed", "onpolicy" or "onpolicy-widened"
  BehaviorSchedule behavior;   ///< actor schedule
  LearnerMode mode;            ///< learner mode of every task
  /// Whether its actor takes --behavior-widen: every method but onpolicy, which stays the
  /// on-policy baseline (its behavior is each learner's own policy exactly, ρ = 1);
  /// onpolicy-widened is the on-policy learner (own windows only) under the widened behavior,
  /// learning off-policy from them with ρ = π/π'.
  bool widened = true;
  /// Parses a method name; throws InputError for an unknown one. `lag_weight` and
  /// `lag_signal` are the switching schedule's (BehaviorSchedule), shared by switching and both onpolicy methods.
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
  BehaviorSpreadOptions spread;     ///< the behavior spread of every method but onpolicy
  LearnerOptions learner;
  /// A task's own learner options where they differ from `learner` (--task-setting, or a
  /// preset's values for one task), keyed by the task's reward name.
  std::map<std::string, LearnerOptions> task_learner;
  EvalOptions eval;
  std::string out_dir = "out";
  unsigned jobs = 1;                ///< trials run in parallel threads (results do not depend on it)
  std::uint64_t record_steps = 0;   ///< crawler: > 0 rolls out every final policy this many steps
                                    ///< (speed in summary.json; trial 0's poses to DIR/poses_*.csv)
  /// Trials (0-based indices, as text) whose shared stream each method writes to
  /// DIR/stream_METHOD_trialK.csv, one row per step; empty writes none.
  std::vector<std::string> stream_csv;

  /// True when --stream-csv names trial `trial`.
  bool streams_trial(std::uint64_t trial) const;
  /// Throws InputError naming the first bad value.
  void validate() const;
  /// Sets `learner` and `task_learner` for this environment's tasks from preset `preset`, the
  /// settings given for every task and the tasks' own (resolve_learner_options,
  /// resolve_task_options), and `spread` from the preset's behavior values for this environment
  /// but for the fields whose keys `spread_given` names (given explicitly: apply_preset_spread);
  /// throws InputError.
  void resolve_preset(const std::string& preset, const std::vector<std::pair<std::string, std::string>>& given,
                      const std::vector<TaskSetting>& task_settings, const std::vector<std::string>& spread_given);
  /// The learner options of task `task`: its own (task_learner) or `learner`.
  const LearnerOptions& learner_for(const std::string& task) const;

  /// The options, listed once: chorus-experiment's flags, the range checks, summary.json's
  /// "config" and chorus.experiment()'s keyword arguments derive from this list. The learner
  /// settings (--preset and one flag per setting) are resolved into `learner` apart from it.
  template <class Self, class Visit>
  static void each_field(Self& c, Visit&& visit) {
    each_env_field(c.env, visit);
    visit(Field("--methods", "comma-separated: switching, fixed, onpolicy, onpolicy-widened").commas(), c.methods);
    visit(Field("--steps", "actor steps per trial").at_least(1), c.steps);
    visit(Field("--trials", "independent trials per method").at_least(1), c.trials);
    visit(Field("--eval-every", "evaluate every task's policy every M steps").at_least(1), c.eval_every);
    visit(Field("--eval-steps", "crawler: steps of each evaluation rollout").at_least(1), c.eval.rollout_steps);
    visit(Field("--seed", "base seed (trial k of every method uses streams derived from it)"), c.seed);
    visit(Field("--switch-every", "steps per task of the switching behavior").at_least(1), c.switch_every);
    visit(Field("--lag-weight", "share of the switching behavior's slots drawn in proportion to each task's lag "
                                "(relative learning progress of its own windows), in [0, 1]; 0 is round robin"),
          c.lag_weight);
    visit(Field("--lag-signal", "what measures a task's lag for --lag-weight: reward (relative change of its "
                                "own-window reward rate) or policy (how far its parameters move during its own "
                                "windows)"),
          c.lag_signal);
    BehaviorSpreadOptions::each_field(c.spread, visit);
    visit(Field("--jobs", "trials run in parallel threads").at_least(1), c.jobs);
    visit(Field("--record-steps", "crawler: roll out every final policy N steps (speeds in summary.json, trial 0 "
                                  "poses as CSV)"),
          c.record_steps);
    visit(Field("--stream-csv", "comma-separated trial indices (0-based): each method writes those trials' shared "
                                "stream to OUT/stream_METHOD_trialK.csv, a row per step (step, followed task, "
                                "observation, action, behavior probability or density, every task's reward)")
              .commas(),
          c.stream_csv);
    visit(Field("--out", "output directory (curves.csv, summary.json, final_params.json)"), c.out_dir);
  }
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
