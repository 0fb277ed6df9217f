#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "chorus/dds/bus.hpp"

#include "chorus/actor.hpp"
#include "chorus/cli_options.hpp"
#include "chorus/registry.hpp"

namespace chorus {

/// Configuration of chorus-actor (one behavior actor publishing its transition stream).
struct ActorConfig {
  EnvOptions env;
  std::string behavior = "switching";  ///< "switching" | "fixed" | "task:NAME"
  std::uint64_t switch_every = 500;    ///< steps per task of the switching schedule, > 0
  std::string preset = "paper";        ///< the preset whose behavior spread is the default (apply_preset)
  BehaviorSpreadOptions spread;        ///< how the behavior spreads beyond the followed policy
  std::string flow = "lossless";       ///< "lossless" | "realtime"
  std::uint32_t batch = 100;           ///< steps per TransitionBatch sample, [1, 100000]
  std::uint64_t steps = 0;             ///< steps to take; 0 = until stopped
  std::uint64_t seed = 1;              ///< run seed (trial 0 of chorus-experiment --seed)
  std::uint32_t wait_learners = 0;     ///< start stepping once this many learners are matched
  double rate = 0.0;                   ///< steps per second; 0 = full speed
  std::uint64_t max_lag = 0;           ///< lossless: wait while a task's θ is older than this many steps (0 = off)
  std::uint32_t params_every = 0;      ///< also take new parameters every this many steps inside a batch (0 = off)
  double gamma = 0.9;                  ///< discount announced in the EnvSpec (learners' default)
  std::uint64_t actor_id = 0;          ///< 0 = derived from host, process and time
  DdsFlags dds;                        ///< --domain, --profiles, --status-period
  std::string out;                     ///< if set: DIR/actor.json at exit

  /// Sets `spread` from preset `preset`'s behavior values for this environment but for the
  /// fields whose flags `parsed` was given (they override it: apply_preset_spread); throws
  /// InputError for an unknown preset.
  void apply_preset(const CLI::App& parsed);
  /// Throws InputError naming the first bad value and its accepted range.
  void validate() const;
  /// The configuration as JSON text (--dump-config, start-up log).
  std::string to_json() const;

  /// The fields, once (flags, ranges and JSON derive from it): visit(Field, value&) each.
  template <class Self, class Visit>
  static void each_field(Self& c, Visit&& visit) {
    each_env_field(c.env, visit);
    visit(Field("--behavior", "behavior schedule: switching | fixed | task:NAME"), c.behavior);
    visit(Field("--switch-every", "steps per task of the switching schedule").at_least(1), c.switch_every);
    visit(Field("--preset", "preset whose behavior spread for this environment the actor takes (the flags below "
                            "override it; the learners take its learner settings): " + preset_help()),
          c.preset);
    BehaviorSpreadOptions::each_field(c.spread, visit);
    visit(Field("--flow", "lossless (wait for the slowest learner) | realtime (never block)"), c.flow);
    visit(Field("--batch", "steps per published batch, 1..100000").in(1, 100000), c.batch);
    visit(Field("--steps", "steps to take (0 = until stopped)"), c.steps);
    DdsFlags::each_field(c.dds, visit);
    visit(Field("--seed", "run seed (reproduces trial 0 of chorus-experiment --seed)"), c.seed);
    visit(Field("--wait-learners", "start once N learners are matched and have published"), c.wait_learners);
    visit(Field("--rate", "steps per second, paced like a robot: a stall is not made up by a burst (0 = full speed)")
              .at_least(0),
          c.rate);
    visit(Field("--max-lag", "lossless: wait while a task's parameters are older than N steps (0 = off)"),
          c.max_lag);
    visit(Field("--params-every",
                "also take new parameters every N steps inside a batch, not only between batches (0 = off); each "
                "step's param_version says which it acted with"),
          c.params_every);
    visit(Field("--gamma", "discount announced to learners (their default), [0, 1)")
              .in(0.0, 1.0, RangeEnds::kOpenHigh),
          c.gamma);
    visit(Field("--actor-id", "actor id (0 = derived from host, process and time)").no_default(), c.actor_id);
    visit(Field("--out", "directory for actor.json (run summary) at exit").no_default(), c.out);
  }
};

/// The actor process: steps the environment under the behavior schedule with a
/// BehaviorActor, publishes EnvSpec, TransitionBatch, ActorStatus and, when the stream ends,
/// EndOfStream; follows the newest valid PolicyParams of each task.
class ActorService {
 public:
  /// Keeps a copy of `config` (validated). `environment`, when given, is stepped instead of
  /// one built from config.env (chorus.serve_actor's Python environment).
  explicit ActorService(ActorConfig config, std::unique_ptr<Environment> environment = nullptr);
  /// Runs until the configured steps are done or Stop() is called; returns the exit code
  /// (1 when the environment failed: the stream was ended cleanly, failure() says why).
  int Run();
  /// The environment's error that ended the last Run() (empty: none).
  const std::string& failure() const { return failure_; }
  /// Requests a clean stop and wakes the loop (not async-signal-safe: run_until_signalled
  /// calls it from its signal-watcher thread).
  void Stop() {
    stop_.store(true);
    notifier_.notify();
  }

 private:
  ActorConfig config_;
  std::unique_ptr<Environment> environment_;
  std::string failure_;
  std::atomic<bool> stop_{false};
  dds::Notifier notifier_;  ///< wakes the loop: data, matches, Stop()
};

}  // namespace chorus
