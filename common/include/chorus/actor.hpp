#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "chorus/config_fields.hpp"
#include "chorus/environment.hpp"
#include "chorus/policy.hpp"
#include "chorus/random.hpp"
#include "chorus/schedule.hpp"
#include "chorus/transition.hpp"

namespace chorus {

/// The behavior spread of an actor (BehaviorSpread) and the step it starts at: the flags
/// --behavior-widen, --behavior-sigma-floor, --behavior-explore-share and
/// --behavior-widen-from of chorus-experiment and chorus-actor, listed once.
struct BehaviorSpreadOptions {
  double widen = 1.0;          ///< σ's factor c, [1, 10]
  double sigma_floor = 0.0;    ///< least σ, a share of the action's width, [0, 0.5]
  double explore_share = 1.0;  ///< share of the steps drawn from the widened behavior, (0, 1]
  std::uint64_t from = 0;      ///< actor step from which the spread applies (0: the start)

  /// The spread these options set.
  BehaviorSpread spread() const { return {widen, sigma_floor, explore_share}; }
  /// Throws InputError for a share with no widened behavior to mix in (it would do nothing);
  /// the ranges are the enclosing config's check_fields.
  void validate() const;

  /// The fields, once (visit(Field, value&) each).
  template <class Self, class Visit>
  static void each_field(Self& c, Visit&& visit) {
    visit(Field("--behavior-widen", "behavior spread factor c in [1, 10]: while following a task the actor samples "
                                    "from its policy with the state-independent spread widened, sigma -> min(c sigma, "
                                    "the parameterization's cap), and publishes that density; 1 follows it exactly "
                                    "(chorus-experiment: onpolicy ignores it, onpolicy-widened takes it)")
              .in(1.0, 10.0),
          c.widen);
    visit(Field("--behavior-sigma-floor", "least behavior spread in [0, 0.5], a share of each action's width: while "
                                          "following a task the actor samples with sigma -> max(sigma, floor) (after "
                                          "--behavior-widen) and publishes that density; 0 adds nothing")
              .in(0.0, 0.5),
          c.sigma_floor);
    visit(Field("--behavior-explore-share", "share p in (0, 1] of the steps the actor draws from the widened behavior "
                                            "(--behavior-widen, --behavior-sigma-floor); the others follow the task's "
                                            "policy itself and the published density is the mixture (1 - p) pi + p pi'; "
                                            "1 widens every step")
              .in(0.0, 1.0, RangeEnds::kOpenLow),
          c.explore_share);
    visit(Field("--behavior-widen-from", "actor step from which --behavior-widen, --behavior-sigma-floor and "
                                         "--behavior-explore-share apply (0: from the start)"),
          c.from);
  }
};

/// The behavior side of the algorithm, without transport: steps an environment under the
/// schedule's behavior policy and records each transition with π'(a|s). Used by the
/// in-process runner and by the actor process, so both produce the same stream from a seed.
class BehaviorActor {
 public:
  /// Takes ownership of `env`; `policy` (same shape for every task) must outlive the actor.
  /// `seed` seeds the action draws (and, offset, a lag-weighted schedule's slot draws).
  BehaviorActor(std::unique_ptr<Environment> env, const Policy& policy, BehaviorSchedule schedule,
                std::uint64_t seed, std::uint64_t actor_id = 0, std::uint32_t epoch = 0);

  /// Makes task `task`'s behavior parameters `theta` (num_params doubles, kept by pointer:
  /// the caller keeps them alive and unchanged except between steps) with `version`.
  void set_params(std::size_t task, const double* theta, std::uint32_t version);
  /// Forgets task `task`'s parameters (a learner left); the schedule skips it.
  void forget_params(std::size_t task);
  /// Adds a task to the schedule (one the environment has no reward channel for: a learner's
  /// reward expression); returns its task index, after every existing one. It acts once
  /// set_params gives it parameters.
  std::size_t add_task();
  /// From the next step on, samples from each followed policy with its state-independent
  /// spread widened by `spread` (Policy::widen_params on a copy of its θ) and publishes that
  /// widened density as π'(a|s), so every learner's ρ = π/π' stays exact. With a share p < 1
  /// only a share p of the steps is drawn from the widened policy and the rest from the
  /// followed one, and the published density is the mixture's, (1 − p) π + p π'. The identity
  /// (the default) samples from the followed policy itself, bit for bit. Throws InputError
  /// unless the factor is finite and >= 1, the floor in [0, 0.5] and the share in (0, 1].
  /// With `from_step` beyond next_seq() the spread starts at that step instead (the steps
  /// before it follow the spread set so far).
  void widen_behavior(const BehaviorSpread& spread, std::uint64_t from_step = 0);
  /// The spread in force (the identity unless widen_behavior() set one that has started).
  const BehaviorSpread& behavior_spread() const { return widen_; }
  /// Steps drawn from the widened policy so far (all steps while the share is 1; none while
  /// the spread is the identity).
  std::uint64_t widened_steps() const { return widened_steps_; }
  /// True when task `task` has behavior parameters.
  bool knows(std::size_t task) const { return known_[task]; }

  /// Performs one step and appends it to `batch` (whose dims must match shape()). When the
  /// environment throws, the exception passes on and `batch` holds only the steps before it.
  void step(TransitionBatch& batch);
  /// Sets `batch`'s header (actor id, epoch, dims) and clears it starting at next_seq().
  void begin_batch(TransitionBatch& batch) const;

  /// The actor id its batches carry.
  std::uint64_t actor_id() const { return actor_id_; }
  /// The epoch (this run of the actor) its batches carry.
  std::uint32_t epoch() const { return epoch_; }
  /// Sequence number of the next step (= steps taken so far).
  std::uint64_t next_seq() const { return next_seq_; }
  /// Policy id that acted in the last step.
  std::int32_t current_policy() const { return current_policy_; }
  /// The environment.
  const Environment& environment() const { return *env_; }
  /// Environment shapes.
  const EnvShape& shape() const { return env_->shape(); }

 private:
  /// Draws this step's action into action_ from the behavior of followed parameters `theta`
  /// at `obs` (widened as widen_ says) and returns the behavior's log density there.
  double sample_behavior(const double* theta, const double* obs);

  std::unique_ptr<Environment> env_;
  const Policy& policy_;
  ScheduleCursor cursor_;
  Rng rng_;
  std::uint64_t actor_id_;
  std::uint32_t epoch_;
  std::vector<double> initial_theta_;
  std::vector<const double*> theta_;
  std::vector<std::uint32_t> version_;
  std::vector<bool> known_;
  BehaviorSpread widen_;
  BehaviorSpread pending_widen_;  ///< the spread widen_behavior() set to start at widen_from_
  std::uint64_t widen_from_ = ~std::uint64_t{0};  ///< step at which pending_widen_ starts (never: none)
  std::vector<double> widened_theta_;  ///< the followed θ, widened (unless widen_ is the identity)
  std::vector<double> action_;
  std::vector<double> rewards_;
  std::uint64_t next_seq_ = 0;
  std::uint64_t widened_steps_ = 0;
  std::int32_t current_policy_ = kInitialPolicy;
};

}  // namespace chorus
