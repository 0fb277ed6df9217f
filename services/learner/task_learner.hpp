#pragma once
#include <chrono>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "actor_follower.hpp"
#include "fleet_members.hpp"
#include "chorus/cadence.hpp"
#include "chorus/checkpoint.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/experiment.hpp"
#include "chorus/fleet.hpp"
#include "chorus/learner.hpp"
#include "chorus/registry.hpp"
#include "chorus/reward_expression.hpp"
#include "learner_service.hpp"

namespace chorus {

/// What a task learner builds from an actor's EnvSpec.
struct ServedSpec {
  EnvShape shape;                        ///< the stream's shape; with --reward one more channel, the task
  std::size_t task = 0;                  ///< reward channel learned
  std::optional<RewardExpression> reward;  ///< --reward: computes channel `task` from each step's signals
  std::unique_ptr<Policy> policy;        ///< the policy family (same as the actor's)
  std::unique_ptr<Evaluator> evaluator;  ///< on the learner's own environment copy, or the stream's estimate
  dds::FlowMode flow = dds::FlowMode::kLossless;
  LearnerOptions options;  ///< in force (γ from the EnvSpec unless --gamma)
};

/// Builds task `task`'s side of `spec`; throws InputError when it cannot serve it (unknown
/// task, an environment this build lacks, shapes that disagree with the announced ones).
ServedSpec serve(const LearnerConfig& config, const std::string& task, const dds::EnvSpecMsg& spec);

/// A task's DDS writers: its parameters and its status, both in its own partition.
struct TaskWriters {
  std::unique_ptr<dds::Writer<dds::PolicyParamsMsg>> params;
  std::unique_ptr<dds::Writer<dds::LearnerStatusMsg>> status;
};

/// What every task learner of a process shares: the followed actor and how its stream stands.
struct SharedStream {
  /// Follows `spec` (announced by writer `publisher`), --actor-id `only_actor`.
  SharedStream(const dds::EnvSpecMsg& spec, std::uint64_t publisher, std::uint64_t only_actor)
      : follower(spec, publisher, only_actor, std::chrono::steady_clock::now()) {}

  ActorFollower follower;                  ///< which actor the process follows
  std::uint64_t actor_steps = 0;           ///< the followed actor's last ActorStatus step count
  std::optional<std::uint64_t> end_total;  ///< its EndOfStream's step count, once announced
  std::uint64_t foreign_batches = 0;       ///< batches of other actors, ignored
  std::uint64_t rejoins = 0;               ///< new participants started against a one-sided discovery
  std::optional<FleetMembers> fleet;       ///< a fleet (named system, no --actor-id): every actor of it
  nlohmann::json history_report;           ///< the summary's "history"
  const std::chrono::steady_clock::time_point run_start = std::chrono::steady_clock::now();
};

/// One task learner at work: its Learner, cadence, evaluator, writers, status and checkpoint.
/// It learns the batch its TaskFeed validated (held by reference), so that several tasks of
/// one process share one reader and one validation.
class TaskLearner {
 public:
  /// Learns `files.task` as `served` says; `batch` and `problem` are the feed's; `writers` may
  /// be null (offline or a bench: nothing is published); `tagged`: log lines name the task.
  TaskLearner(const LearnerConfig& config, TaskFiles files, std::uint64_t learner_id, const SharedStream& shared,
              ServedSpec served, const TransitionBatch& batch, const BatchProblem& problem, TaskWriters* writers,
              bool tagged);

  /// Resumes from `resumed` (if any), writes the first checkpoint and opens curves.csv;
  /// returns an exit code on failure (bad or unwritable checkpoint), none when ready.
  std::optional<int> start(const std::optional<LearnerCheckpoint>& resumed);
  /// Feeds the feed's batch (stream `stream` from `first_seq`, `size` steps) through the cadence;
  /// a fleet's cadence runs along the steps received from all its actors.
  void feed(StreamId stream, std::uint64_t first_seq, std::size_t size);
  /// Publishes θ, bound to the followed actor's current run; in a fleet, one sample per member
  /// (PolicyParams is keyed by task and actor), each bound to that actor's current run.
  void publish();
  /// Publishes again for an actor (or epoch) not published for since it appeared.
  void publish_if_stale();
  /// A fleet member is gone: its stream (its traces) is dropped; θ stays.
  void drop_stream(std::uint64_t actor_id) { fleet_.drop(actor_id); }
  /// How far `actor_id`'s stream got (none: no stream of it).
  std::optional<std::uint64_t> stream_next_seq(std::uint64_t actor_id) const { return fleet_.next_seq_of(actor_id); }
  /// The writers after a new participant (null: none).
  void rebind(TaskWriters* writers) { writers_ = writers; }
  /// Writes the checkpoint now (throws std::runtime_error when it cannot).
  void save_checkpoint_now();
  /// Writes the checkpoint when configured; a failure is logged (an error when `final`).
  void save_checkpoint_logged(bool final);
  /// Publishes a LearnerStatus and logs the window's figures.
  void report_status();
  /// The end: final evaluation, parameters, status and checkpoint.
  void finish_stream();
  /// Waits until the final parameters are acknowledged, until `deadline`.
  void wait_acknowledged(std::chrono::steady_clock::time_point deadline);
  /// Logs the totals and writes final_params.json (when --out).
  void write_outputs(const char* finished_by);

  /// The task's name.
  const std::string& task() const { return files_.task; }
  /// What it serves (the feed reads its shape and reward expression).
  ServedSpec& served() { return served_; }
  /// Its Learner (θ and everything shared by the streams).
  Learner& learner() { return fleet_.learner(); }
  /// Its Learner.
  const Learner& learner() const { return fleet_.learner(); }

 private:
  void evaluate(std::uint64_t step);
  dds::LearnerStatusMsg publish_status(bool finished);
  void publish_for(std::uint64_t actor_id, std::uint32_t epoch, std::uint64_t stream_seq);
  void fill_streams(dds::LearnerStatusMsg& status) const;
  nlohmann::json summary(const char* finished_by) const;
  std::string tag() const { return tagged_ ? files_.task + ": " : std::string(); }

  const LearnerConfig& config_;
  const TaskFiles files_;
  const std::uint64_t learner_id_;
  const SharedStream& shared_;
  ServedSpec served_;
  const EnvShape shape_;
  const std::string method_;
  const bool tagged_;
  FleetLearner fleet_;  ///< one stream (unnamed system: the followed actor) or one per fleet member
  Learner& learner_;
  LearnerCadence cadence_;
  TaskWriters* writers_;
  std::unique_ptr<CurveWriter> curves_;
  std::uint32_t version_ = 0;
  std::map<std::uint64_t, std::uint32_t> published_for_;  ///< actor id -> epoch of the last publication for it
  double last_metric_ = std::numeric_limits<double>::quiet_NaN();
  double reward_total_ = 0.0;  ///< the task's reward summed over the steps trained by this process
  std::chrono::steady_clock::time_point status_window_start_ = shared_.run_start;
  std::uint64_t status_window_seq_ = 0;
  LearnerCounters logged_;
};

/// The task learners of one process behind one stream: each batch is validated once (and,
/// for a single --reward task, given its reward channel first), then fed to every task.
class TaskFeed {
 public:
  /// A backlog is fed to several tasks in groups (on_batches) of at most this many batches,
  /// closed once this many steps are in: 256 tasks' state does not stay in the caches, and
  /// batch by batch each batch reloads every task's (docs/performance.md, "Many tasks").
  static constexpr std::size_t kGroupBatches = 64, kGroupSteps = 4096;

  /// The batch the reader (or a replay) takes into; the tasks learn it by reference.
  TransitionBatch& batch() { return batch_; }
  /// The last batch's validation result.
  const BatchProblem& problem() const { return problem_; }
  /// Adds a task (made with batch() and problem()).
  void add(std::unique_ptr<TaskLearner> task) { tasks_.push_back(std::move(task)); }
  /// Validates batch() once and feeds it to every task.
  void on_batch();
  /// The first `count` batches of `group`, each validated once, fed task by task: each task
  /// learns all of them before the next task starts, so that its state stays in the caches
  /// (hundreds of tasks' state does not fit them). Each task learns what on_batch() per batch,
  /// in order, would teach it. The batches pass through batch() and are left in `group` (with
  /// the --reward tasks' channels appended, as on_batch() appends them to batch()).
  void on_batches(std::vector<TransitionBatch>& group, std::size_t count);
  /// The tasks, in the order given.
  const std::vector<std::unique_ptr<TaskLearner>>& tasks() const { return tasks_; }
  /// The first step some task has not learned yet (every task learns the same stream; their
  /// positions differ only after resuming from different checkpoints).
  std::uint64_t next_seq() const;

 private:
  /// Computes batch()'s --reward channels and validates it (every task counts a refusal).
  BatchProblem prepare();
  /// Feeds batch() (its validation in problem_) to `task`.
  void feed(TaskLearner& task);

  TransitionBatch batch_;
  BatchProblem problem_ = BatchProblem::kOk;
  std::vector<BatchProblem> group_problems_;  ///< on_batches: each batch's validation
  std::vector<std::unique_ptr<TaskLearner>> tasks_;
};

}  // namespace chorus
