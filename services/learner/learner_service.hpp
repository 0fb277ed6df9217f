#pragma once
#include <atomic>
#include <cstdint>
#include <string>

#include "chorus/dds/bus.hpp"

#include "chorus/cli_options.hpp"

namespace chorus {

/// Exit code of chorus-learner when no actor appeared within --wait-timeout.
constexpr int kExitNoActor = 3;

/// Configuration of chorus-learner (one task learner consuming an actor's stream).
struct LearnerConfig {
  std::string task;                    ///< reward channel of the EnvSpec to learn
  std::string mode = "offpolicy";      ///< "offpolicy" | "onpolicy"
  LearnerFlags learner;                ///< the core learner options as flags
  bool gamma_given = false;            ///< false: γ comes from the actor's EnvSpec
  std::uint64_t publish_every = 1000;  ///< publish θ every this many consumed steps, >= 1
  std::uint64_t eval_every = 1000;  ///< evaluate every this many actor steps, >= 1
  std::uint64_t eval_steps = 2000;  ///< crawler: steps per evaluation rollout
  DdsFlags dds;                        ///< --domain, --profiles, --status-period
  std::string out;                  ///< if set: DIR/curves.csv and DIR/final_params.json
  double wait_timeout = 30.0;       ///< seconds to wait for an actor's EnvSpec, > 0
  double end_grace = 2.0;           ///< realtime: seconds without data after EndOfStream before finishing
  std::uint64_t actor_id = 0;       ///< follow only this actor (0 = the first one seen)
  std::string checkpoint;           ///< if set: resume from this file when it exists, and save to it
  double checkpoint_every = 60.0;   ///< seconds between checkpoints (and one at clean shutdown), > 0
  std::int64_t ownership_strength = 0;  ///< OWNERSHIP_STRENGTH of the parameters: the strongest live learner acts

  /// Throws InputError naming the first bad value and its accepted range.
  void validate() const;
  /// The configuration as JSON text.
  std::string to_json() const;
};

/// The learner process: reads the EnvSpec, builds its own policy and evaluator copy, learns
/// task `task` from the TransitionBatch stream with the core Learner (the same class as the
/// in-process runner), publishes PolicyParams and LearnerStatus, and at the end of the
/// stream (or on Stop()) writes its outputs and publishes its final parameters.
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
