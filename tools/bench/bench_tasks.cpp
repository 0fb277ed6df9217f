#include "bench_tasks.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "bench_learner.hpp"
#include "bench_replay.hpp"
#include "chorus/maze.hpp"
#include "load_average.hpp"
#include "task_learner.hpp"

namespace chorus::bench {
namespace {

/// The EnvSpec an actor of `text` would announce (what the task learners serve).
dds::EnvSpecMsg maze_spec(const std::string& text, double gamma) {
  dds::EnvSpecMsg spec;
  spec.actor_id = 1;
  spec.epoch = 1;
  spec.shape = env_shape("maze", text);
  spec.config_text = text;
  spec.behavior = "fixed";
  spec.flow = "lossless";
  spec.seed = 1;
  spec.gamma = gamma;
  return spec;
}

/// Feeds batches[first..] to `feed` as the learner process feeds a backlog: in groups of at most
/// TaskFeed::kGroupBatches batches, closed once TaskFeed::kGroupSteps steps are in.
void feed_grouped(TaskFeed& feed, const std::vector<TransitionBatch>& batches, std::size_t first) {
  std::vector<TransitionBatch> group(TaskFeed::kGroupBatches);
  while (first < batches.size()) {
    std::size_t count = 0, steps = 0;
    while (first < batches.size() && count < TaskFeed::kGroupBatches && steps < TaskFeed::kGroupSteps) {
      group[count] = batches[first++];  // as a reader's take() fills it
      steps += group[count++].size();
    }
    feed.on_batches(group, count);
  }
}

/// Seconds to feed batches[1..] to `tasks` fresh task learners (batch 0, with the first
/// evaluation, is the untimed warm-up), batch by batch or (`grouped`) as a backlog.
double time_feed(const LearnerConfig& config, const dds::EnvSpecMsg& spec, const std::vector<TransitionBatch>& batches,
                 std::size_t tasks, bool grouped) {
  SharedStream shared(spec, 0, 0);
  TaskFeed feed;
  for (std::size_t k = 0; k < tasks; ++k) {
    const std::string task = "goal" + std::to_string(k);
    feed.add(std::make_unique<TaskLearner>(config, TaskFiles{task, "", ""}, 1, shared, serve(config, task, spec),
                                           feed.batch(), feed.problem(), nullptr, true));
    (void)feed.tasks().back()->start(std::nullopt);
  }
  feed.batch() = batches[0];
  feed.on_batch();
  const auto start = std::chrono::steady_clock::now();
  if (grouped) feed_grouped(feed, batches, 1);
  for (std::size_t i = 1; !grouped && i < batches.size(); ++i) {
    feed.batch() = batches[i];  // as a reader's take() fills it
    feed.on_batch();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (feed.next_seq() != batches.back().first_seq + batches.back().size())
    throw std::runtime_error("task_scaling: the task learners did not learn the whole stream");
  return seconds;
}

/// One row: T task learners against the single learner over the same stream.
TaskScalingResult scale(std::size_t tasks, std::size_t steps, std::size_t batch, int repeats,
                        const std::string& maze_dir) {
  const std::string text = open_maze_text(tasks);
  if (!maze_dir.empty()) std::ofstream(maze_dir + "/tasks-" + std::to_string(tasks) + ".maze") << text;
  LearnerConfig config;
  config.eval_every = 1000000000;  // the first evaluation only (in the warm-up batch)
  const auto policy = make_policy("maze", text);
  const TransitionBatch stream = record_stream("maze", text, *policy, steps, 1);
  const std::vector<TransitionBatch> batches = cut_batches(stream, batch);
  const dds::EnvSpecMsg spec = maze_spec(text, config.learner.resolve("maze").gamma);
  const LearnerOptions options = serve(config, "goal0", spec).options;
  TaskScalingResult r;
  r.tasks = tasks;
  r.steps = stream.size() - batches[0].size();
  double best = 1e300, best_grouped = 1e300;
  for (int i = 0; i < repeats; ++i) {  // alternating with the single learner, under the same load
    best = std::min(best, time_feed(config, spec, batches, tasks, false));
    best_grouped = std::min(best_grouped, time_feed(config, spec, batches, tasks, true));
    // As many updates as the T learners make (T passes), so that both runs last as long and
    // meet the same preemptions on a shared machine.
    r.single_learner_updates_per_s =
        std::max(r.single_learner_updates_per_s, learner_updates_per_s(*policy, stream, options, 1, tasks));
  }
  r.updates_per_s_total = static_cast<double>(r.steps * tasks) / best;
  r.ratio = r.updates_per_s_total / r.single_learner_updates_per_s;
  r.grouped_updates_per_s_total = static_cast<double>(r.steps * tasks) / best_grouped;
  r.grouped_ratio = r.grouped_updates_per_s_total / r.single_learner_updates_per_s;
  r.load_average = load_average_1min();
  return r;
}

}  // namespace

nlohmann::json run_task_scaling(const std::vector<long>& task_counts, std::size_t steps, std::size_t batch,
                                int repeats, const std::string& maze_dir) {
  if (!maze_dir.empty()) std::filesystem::create_directories(maze_dir);
  const auto level = spdlog::get_level();
  spdlog::set_level(spdlog::level::warn);  // no "learning task" line per task
  std::printf("task_scaling: open maze with T goal tasks, fixed behavior, %zu steps in batches of %zu, fed in one "
              "thread to T task learners (the learner process's loop core, no DDS) vs chorus::Learner alone; mazes "
              "in %s\n",
              steps, batch, maze_dir.empty() ? "(not written)" : maze_dir.c_str());
  nlohmann::json rows = nlohmann::json::array();
  for (const long t : task_counts) {
    const TaskScalingResult r = scale(static_cast<std::size_t>(t), steps, batch, repeats, maze_dir);
    std::printf("task_scaling T=%zu: %.2f M updates/s total (%.0f k per task); single learner %.2f M/s; ratio %.2f; "
                "as a backlog %.2f M/s, ratio %.2f (load %.2f)\n",
                r.tasks, r.updates_per_s_total / 1e6, r.updates_per_s_total / 1e3 / static_cast<double>(r.tasks),
                r.single_learner_updates_per_s / 1e6, r.ratio, r.grouped_updates_per_s_total / 1e6, r.grouped_ratio,
                r.load_average);
    std::fflush(stdout);
    rows.push_back({{"tasks", r.tasks},
                    {"steps", r.steps},
                    {"updates_per_s_total", r.updates_per_s_total},
                    {"single_learner_updates_per_s", r.single_learner_updates_per_s},
                    {"ratio", r.ratio},
                    {"grouped_updates_per_s_total", r.grouped_updates_per_s_total},
                    {"grouped_ratio", r.grouped_ratio},
                    {"load_average", r.load_average}});
  }
  spdlog::set_level(level);
  return rows;
}

}  // namespace chorus::bench
