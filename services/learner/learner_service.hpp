#pragma once
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "chorus/dds/bus.hpp"

#include "chorus/cli_options.hpp"

namespace chorus {

/// Exit code of chorus-learner when no actor appeared within --wait-timeout.
constexpr int kExitNoActor = 3;

/// One task of a learner process: its name and where its files go (LearnerConfig::task_files).
struct TaskFiles {
  std::string task;        ///< the task's name
  std::string checkpoint;  ///< its checkpoint file (empty: none)
  std::string out;         ///< its directory of curves.csv and final_params.json (empty: none)
};

/// Configuration of chorus-learner (task learners consuming one actor's stream).
struct LearnerConfig {
  std::string task;                    ///< reward channel(s) of the EnvSpec to learn, comma-separated (or the --reward task's name)
  std::string tasks_from;              ///< if set: a file naming the tasks, one per line (instead of --task)
  std::string reward;                  ///< if set: the task's reward, an expression over the stream's raw signals
  std::string mode = "offpolicy";      ///< "offpolicy" | "onpolicy"
  LearnerFlags learner;                ///< the core learner options as flags
  bool gamma_given = false;            ///< false: γ comes from the actor's EnvSpec
  std::uint64_t publish_every = 1000;  ///< publish θ every this many consumed steps, >= 1
  std::uint64_t eval_every = 1000;  ///< evaluate every this many actor steps, >= 1
  std::uint64_t eval_steps = 2000;  ///< crawler: steps per evaluation rollout; python: steps the estimate weights
  DdsFlags dds;                        ///< --domain, --profiles, --status-period
  std::string out;                  ///< if set: DIR/curves.csv and DIR/final_params.json
  double wait_timeout = 30.0;       ///< seconds to wait for an actor's EnvSpec, > 0
  double end_grace = 2.0;           ///< realtime: seconds without data after EndOfStream before finishing
  std::uint64_t actor_id = 0;       ///< follow only this actor (0 = the first one seen)
  std::string checkpoint;           ///< if set: resume from this file when it exists, and save to it
  double checkpoint_every = 60.0;   ///< seconds between checkpoints (and one at clean shutdown), > 0
  std::vector<std::string> history;  ///< recorded MCAP files or directories to learn first (chorus-record)
  bool offline = false;              ///< learn `history` and exit, without joining a domain
  double history_wait = 5.0;         ///< live: seconds to wait for the recording to reach the live stream, >= 0
  int ownership_strength = 0;  ///< OWNERSHIP_STRENGTH of the parameters: the strongest live learner acts

  /// Throws InputError naming the first bad value and its accepted range.
  void validate() const;
  /// The tasks of --task or --tasks-from, in order; throws InputError for none, both flags, an
  /// unreadable file, a duplicate or a name that cannot be a DDS partition.
  std::vector<std::string> tasks() const;
  /// Each task with its files: one task keeps --checkpoint and --out as given; several take
  /// --out/TASK/ and a --checkpoint pattern with {task} (required then). Throws InputError.
  std::vector<TaskFiles> task_files() const;
  /// The tasks for names and logs: "goal0", or "goal0+3" for goal0 and three more.
  std::string label() const;
  /// True when the learner learns a fleet: every actor of its named system (--system without
  /// --actor-id; docs/fleet.md). Otherwise it follows one actor.
  bool fleet() const { return !dds.system.empty() && actor_id == 0; }
  /// The configuration as JSON text (gamma_given is not in it: the learner settings show it).
  std::string to_json() const;

  /// The fields, once (flags, ranges and JSON derive from it): visit(Field, value&) each.
  template <class Self, class Visit>
  static void each_field(Self& c, Visit&& visit) {
    visit(Field("--task",
                "task(s) to learn: reward channel names of the actor's EnvSpec, comma-separated (one process, one "
                "transition reader, one learner per task)")
              .no_default(),
          c.task);
    visit(Field("--tasks-from", "a file naming the tasks to learn, one per line ('#' comments), instead of --task")
              .no_default(),
          c.tasks_from);
    visit(Field("--reward",
                "a task the actor never had: its reward as an expression over the EnvSpec's raw signals "
                "(muParser syntax, e.g. '100 * (state == 3 && action == 0)')")
              .no_default(),
          c.reward);
    visit(Field("--mode", "offpolicy (every transition, importance-weighted) | onpolicy"), c.mode);
    visit(Field("--preset", "").as("learner"), c.learner);  // --preset and one flag per learner setting
    visit(Field("--publish-every", "publish parameters every N consumed steps").at_least(1), c.publish_every);
    DdsFlags::each_field(c.dds, visit);
    visit(Field("--eval-every", "evaluate the policy every M actor steps").at_least(1), c.eval_every);
    visit(Field("--eval-steps", "crawler: steps of each evaluation rollout; python: stream steps the estimate weights")
              .at_least(1), c.eval_steps);
    visit(Field("--out", "directory for curves.csv and final_params.json (several tasks: DIR/TASK/)").no_default(),
          c.out);
    visit(Field("--wait-timeout", "seconds to wait for an actor (exit 3 after)")
              .in(0.0, 86400.0, RangeEnds::kOpenLow, "seconds"),
          c.wait_timeout);
    visit(Field("--end-grace", "realtime: seconds without data after the end of stream").in(0.0, 3600.0,
                                                                                             RangeEnds::kClosed,
                                                                                             "seconds"),
          c.end_grace);
    visit(Field("--actor-id", "follow only this actor (0 = the first one seen)").no_default(), c.actor_id);
    visit(Field("--checkpoint",
                "learner checkpoint: resumed from when it exists, written every --checkpoint-every s and at exit "
                "(several tasks: a pattern with {task}, e.g. ckpt/{task}.ckpt)")
              .no_default(),
          c.checkpoint);
    visit(Field("--checkpoint-every", "seconds between checkpoints, > 0").in(0.0, 1e9, RangeEnds::kOpenLow,
                                                                              "seconds"),
          c.checkpoint_every);
    visit(Field("--history", "chorus-record MCAP files or directories: learn the recorded stream first, then join live")
              .no_default(),
          c.history);
    visit(Field("--offline", "learn the --history files and exit, without joining a domain"), c.offline);
    visit(Field("--history-wait", "live: seconds to wait for the recording to reach the live stream (then: a gap)")
              .in(0.0, 3600.0, RangeEnds::kClosed, "seconds"),
          c.history_wait);
    visit(Field("--ownership-strength",
                "hot standby: of the learners of one task, the actor follows the strongest live one")
              .in(0.0, dds::kMaxOwnershipStrength),
          c.ownership_strength);
  }
};

/// The learner process: reads the EnvSpec, builds its own policy and evaluator copy per task,
/// learns each task from the one TransitionBatch stream with the core Learner (the same class
/// as the in-process runner), publishes each task's PolicyParams and LearnerStatus in its
/// partition, and at the end of the stream (or on Stop()) writes the outputs and publishes the
/// final parameters.
class LearnerService {
 public:
  /// Keeps a copy of `config` (validated).
  explicit LearnerService(LearnerConfig config);
  /// Runs until the stream ends or Stop(); returns the exit code (0, 2 bad task/EnvSpec, 3 no actor).
  int Run();
  /// Requests a clean stop and wakes the loop (not async-signal-safe: run_until_signalled
  /// calls it from its signal-watcher thread).
  void Stop() {
    stop_.store(true);
    notifier_.notify();
  }

 private:
  LearnerConfig config_;
  std::atomic<bool> stop_{false};
  dds::Notifier notifier_;  ///< wakes the loop: data, matches, Stop()
};

}  // namespace chorus
