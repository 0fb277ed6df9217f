#pragma once
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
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
/// refuses malformed, stale or misplaced samples, drops a task whose learner is gone, and
/// records the schedule's joins and departures. A task the environment does not have (a
/// learner's reward expression) joins as a new task index, after the environment's ones.
class BehaviorParams {
 public:
  /// Tracks the tasks of `shape` (θ of `num_params` values) for `actor`.
  BehaviorParams(const EnvShape& shape, std::size_t num_params, BehaviorActor& actor);

  /// One sample (instance state changes, meta.valid_data false, are ignored: departures come
  /// by unmatching). True when accepted.
  bool receive(const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta);
  /// Writer `publisher` is gone: every task whose parameters it wrote leaves the schedule.
  void lost(std::uint64_t publisher);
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
  /// not written yet).
  bool stale(std::uint64_t step, std::uint64_t max_lag, std::uint64_t batch) const;
  /// The version of task `task`'s parameters in use (0 before any).
  std::uint32_t version(std::size_t task) const { return tasks_.at(task).version; }
  /// Samples accepted so far.
  std::uint64_t accepted() const { return accepted_; }
  /// Samples refused so far.
  std::uint64_t rejected() const { return rejected_; }
  /// Joins and departures: [{event, task, step}].
  const nlohmann::json& events() const { return events_; }

 private:
  /// One task's behavior parameters as the actor holds them.
  struct TaskParams {
    std::vector<double> theta;  ///< storage BehaviorActor points at (never reallocated; moves keep it)
    bool known = false;
    std::uint64_t learner_id = 0;
    std::uint64_t publisher = 0;  ///< writer handle hash of the accepted samples
    std::uint32_t version = 0;
    std::uint64_t fresh_at = 0;       ///< actor step θ is current for: its stream_seq, or the join step
    std::uint64_t publish_every = 0;  ///< the learner's publication period (steps)
  };

  void accept(std::size_t task, const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta);
  void refuse(const dds::PolicyParamsMsg& msg, const std::string& problem, std::uint32_t kept_version);
  void forget(std::size_t task);
  void record(const char* event, std::size_t task);

  int task_index(const std::string& task) const;

  std::vector<std::string> names_;  ///< task names by index: the environment's, then the joined ones
  std::size_t num_params_;
  BehaviorActor& actor_;
  std::vector<TaskParams> tasks_;
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
  nlohmann::json events_ = nlohmann::json::array();
};

}  // namespace chorus
