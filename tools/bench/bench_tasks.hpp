#pragma once
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace chorus::bench {

/// One row of the task_scaling case.
struct TaskScalingResult {
  std::size_t tasks = 0;                    ///< goal tasks of the generated maze, one learner each
  std::size_t steps = 0;                    ///< stream steps fed per timed run (after a warm-up batch)
  double updates_per_s_total = 0;           ///< learner updates per second over every task, one thread
  double single_learner_updates_per_s = 0;  ///< chorus::Learner alone over the same stream
  double ratio = 0;                         ///< updates_per_s_total / single_learner_updates_per_s
  double grouped_updates_per_s_total = 0;   ///< the same batches fed as a backlog (TaskFeed::on_batches groups)
  double grouped_ratio = 0;                 ///< grouped_updates_per_s_total / single_learner_updates_per_s
  double load_average = 0;                  ///< 1-minute load average after the row
};

/// chorus-bench's "task_scaling" case: for each T of `task_counts`, a generated open maze with
/// T goal tasks (open_maze_text, written to MAZE_DIR/tasks-T.maze for by-hand runs of the real
/// processes), a fixed-behavior stream of `steps` steps in batches of `batch`, fed in one thread
/// through the learner process's loop core without DDS (one TaskFeed: one validation per
/// batch, T TaskLearners with their cadences; no evaluation after the first batch, parameters
/// built at the default --publish-every and not sent), against chorus::Learner alone making
/// as many updates (T passes over the stream); and the same batches fed as the process feeds a
/// backlog, in groups of TaskFeed::kGroupBatches batches up to TaskFeed::kGroupSteps steps,
/// task by task; alternating, best of `repeats` each. Prints one line per T; returns the rows as JSON.
nlohmann::json run_task_scaling(const std::vector<long>& task_counts, std::size_t steps, std::size_t batch,
                                int repeats, const std::string& maze_dir);

}  // namespace chorus::bench
