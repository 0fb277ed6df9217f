#include "progress.hpp"

#include <chrono>
#include <thread>

#include "chorus/app/timing.hpp"
#include "chorus/dds/bus.hpp"
#include "text.hpp"

namespace chorus {
namespace {

using monitor::fmt;
using monitor::fmt_si;

std::string behavior_name(const dds::ActorStatusMsg& s, const std::vector<std::string>& names) {
  if (s.current_policy < 0) return "initial";
  const auto k = static_cast<std::size_t>(s.current_policy);
  return k < names.size() ? names[k] : std::to_string(s.current_policy);
}

/// Takes what the readers hold into `view`.
template <class Readers>
void take_all(Readers& readers, ProgressView& view) {
  dds::LearnerStatusMsg l;
  dds::ActorStatusMsg a;
  dds::EnvSpecMsg spec;
  dds::SampleMeta meta;
  while (readers.learners->take(l, &meta))
    if (meta.valid_data) view.learners[l.task] = l;
  while (readers.actors->take(a, &meta))
    if (meta.valid_data) view.actors[a.actor_id] = a;
  while (readers.specs->take(spec, &meta))
    if (meta.valid_data) view.task_names[spec.actor_id] = spec.shape.reward_names;
}

}  // namespace

std::string render_progress(const ProgressView& view) {
  monitor::Table actors({"ACTOR", "STEP", "STEPS/S", "BEHAVIOR", "TASKS", "LEARNERS", "STATE"});
  for (const auto& [id, s] : view.actors) {
    const auto names = view.task_names.find(id);
    actors.add({monitor::hex_id(id), std::to_string(s.steps), fmt_si(s.steps_per_second),
                behavior_name(s, names == view.task_names.end() ? std::vector<std::string>{} : names->second),
                std::to_string(s.known_tasks.size()), std::to_string(s.matched_learners),
                s.finished ? "finished" : "running"});
  }
  const std::string metric = view.learners.empty() ? "METRIC" : view.learners.begin()->second.metric;
  monitor::Table learners({"TASK", "STEP", "STEPS/S", metric, "RHO-MEAN", "RHO-MAX", "ESS", "RESETS", "GAPS",
                           "MISSED", "VER", "STATE"});
  for (const auto& [task, s] : view.learners)
    learners.add({task, std::to_string(s.next_seq), fmt_si(s.steps_per_second), fmt(s.metric_value, 4),
                  fmt(s.mean_rho), fmt(s.max_rho), fmt(s.effective_sample_size), std::to_string(s.trace_resets),
                  std::to_string(s.gaps), std::to_string(s.steps_missed), std::to_string(s.params_version),
                  s.finished ? "done" : "learning"});
  std::string table = "---- progress\n";
  if (!actors.empty()) table += actors.render();
  if (!learners.empty()) table += learners.render();
  return table;
}

void progress_loop(const std::map<std::string, std::string>& vars, double period, const std::atomic<bool>& done,
                   Console& console) {
  dds::ParticipantConfig config;
  config.domain = std::stoi(vars.at("domain"));
  config.profiles_file = vars.at("profiles");
  config.name = "chorus-launch";
  config.system = vars.at("system");
  dds::Participant participant(config);
  struct {
    std::unique_ptr<dds::Reader<dds::LearnerStatusMsg>> learners;
    std::unique_ptr<dds::Reader<dds::ActorStatusMsg>> actors;
    std::unique_ptr<dds::Reader<dds::EnvSpecMsg>> specs;
  } readers{participant.learner_status_reader(nullptr), participant.actor_status_reader(nullptr),
            participant.env_spec_reader(nullptr)};
  ProgressView view;
  app::PeriodicDeadline table_due(period, app::Clock::now() + app::seconds(period));
  while (!done.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    take_all(readers, view);
    if (table_due.due(app::Clock::now())) console.block(render_progress(view));
  }
}

}  // namespace chorus
