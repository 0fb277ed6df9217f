#pragma once
#include <chrono>
#include <cstddef>
#include <functional>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "chorus/actor.hpp"
#include "chorus/dds/bus.hpp"

namespace chorus {

/// Why a PolicyParams sample is refused for a task whose θ has `num_params` values, when the
/// task's current parameters come from `current_learner` at `current_version` (`known`);
/// empty when accepted.
std::string check_params(const dds::PolicyParamsMsg& msg, std::size_t num_params, bool known,
                         std::uint64_t current_learner, std::uint32_t current_version);

/// The newest valid PolicyParams of each task, handed to the BehaviorActor as its behavior
/// parameters. Fed the samples a reader took (with their SampleMeta) and the writers it lost:
/// refuses malformed, stale or misplaced samples and those of learners bound to another actor
/// or epoch (foreign), hands a task over to a standby learner when its learner is gone, drops
/// it when none takes over, and records the schedule's joins and departures. A task the
/// environment does not have (a learner's reward expression) joins as a new task index,
/// after the environment's ones.
///
/// Which of several live learners of one task acts is not decided here: PolicyParams is
/// OWNERSHIP EXCLUSIVE, so the reader delivers only the strongest one's samples (hot standby).
class BehaviorParams {
 public:
  using Clock = std::chrono::steady_clock;

  /// Tracks the tasks of `shape` (θ of `num_params` values) for `actor`; a task whose learner
  /// is gone keeps its θ for `handover_seconds`, waiting for a standby's sample.
  BehaviorParams(const EnvShape& shape, std::size_t num_params, BehaviorActor& actor,
                 double handover_seconds = 2.0);

  /// One sample (instance state changes, meta.valid_data false, are ignored: departures come
  /// by unmatching). True when accepted.
  bool receive(const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta);
  /// Writer `publisher` is gone at `now`: every task whose parameters it wrote leaves the
  /// schedule, or, when `may_take_over(task name)` says another learner's writer of the task
  /// is matched (a standby), waits for its sample until expire().
  void lost(std::uint64_t publisher, Clock::time_point now,
            const std::function<bool(const std::string&)>& may_take_over);
  /// Tasks whose learner is gone since more than the hand-over time before `now` leave the schedule.
  void expire(Clock::time_point now);
  /// Takes every waiting sample of `reader` and its lost writers (the service's poll).
  void poll(dds::Reader<dds::PolicyParamsMsg>& reader);

  /// Number of tasks with parameters (in the schedule).
  std::size_t known_count() const;
  /// Name of task index `task` (the environment's, then the tasks that joined), or "initial"
  /// for kInitialPolicy.
  std::string task_name(std::int32_t task) const;
  /// Names of the tasks in the schedule.
  std::vector<std::string> known_tasks() const;
  /// True when some scheduled task's θ is more than `max_lag` steps older than `step`. A
  /// learner cannot be fresher than its publication period: its bound is raised to
  /// publish_every + `batch` (otherwise the actor would wait for a θ that needs steps it has
  /// not written yet). A task whose learner is gone (in hand-over) is never stale: its standby
  /// publishes only once it gets new steps.
  bool stale(std::uint64_t step, std::uint64_t max_lag, std::uint64_t batch) const;
  /// How many steps the stalest scheduled θ (not in hand-over) is older than `step`: step minus
  /// the step it is current for; 0 without tasks.
  std::uint64_t lag(std::uint64_t step) const;
  /// How many steps task index `task`'s θ is older than `step` (0 for kInitialPolicy, a task
  /// without parameters or one in hand-over): the age of what the behavior acts with.
  std::uint64_t lag_of(std::int32_t task, std::uint64_t step) const;
  /// The version of task `task`'s parameters in use (0 before any).
  std::uint32_t version(std::size_t task) const { return tasks_.at(task).version; }
  /// Samples accepted so far.
  std::uint64_t accepted() const { return accepted_; }
  /// Samples refused so far (malformed, stale, misplaced).
  std::uint64_t rejected() const { return rejected_; }
  /// Samples of learners bound to another actor or epoch, refused so far.
  std::uint64_t foreign() const { return foreign_; }
  /// Samples of a weaker learner of a task refused while a stronger one is followed and live
  /// (queued before DDS ownership passed; see outranked()).
  std::uint64_t outranked() const { return outranked_; }
  /// Hand-overs to another learner of a known task (a standby taking over, or a stronger one).
  std::uint64_t switches() const { return switches_; }
  /// Joins and departures: [{event, task, step}].
  const nlohmann::json& events() const { return events_; }

 private:
  /// One task's behavior parameters as the actor holds them.
  struct TaskParams {
    std::vector<double> theta;  ///< storage BehaviorActor points at (never reallocated)
    bool known = false;
    std::uint64_t learner_id = 0;
    std::uint64_t publisher = 0;  ///< writer handle hash of the accepted samples
    std::uint32_t version = 0;
    std::uint64_t fresh_at = 0;       ///< actor step θ is current for: its stream_seq, or the join step
    std::uint64_t publish_every = 0;  ///< the learner's publication period (steps)
    std::int32_t strength = 0;        ///< the learner's ownership strength
    bool orphaned = false;            ///< its learner is gone; kept until orphaned_at + hand-over time
    Clock::time_point orphaned_at;
  };

  void accept(std::size_t task, const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta);
  void refuse(const dds::PolicyParamsMsg& msg, const std::string& problem, std::uint32_t kept_version);
  /// True when `msg` comes from another learner weaker than the live one `p` follows.
  static bool outranked(const TaskParams& p, const dds::PolicyParamsMsg& msg);
  void refuse_outranked(const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta, const TaskParams& followed);
  void refuse_foreign(const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta);
  void forget(std::size_t task);
  void record(const char* event, std::size_t task);

  int task_index(const std::string& task) const;

  std::vector<std::string> names_;  ///< task names by index: the environment's, then the joined ones
  std::size_t num_params_;
  BehaviorActor& actor_;
  std::vector<TaskParams> tasks_;
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t foreign_ = 0;
  std::uint64_t switches_ = 0;
  std::uint64_t outranked_ = 0;
  Clock::duration handover_;
  std::set<std::uint64_t> foreign_logged_;  ///< publishers whose foreign samples were logged
  std::set<std::uint64_t> outranked_logged_;  ///< publishers whose outranked samples were logged
  nlohmann::json events_ = nlohmann::json::array();
};

}  // namespace chorus
