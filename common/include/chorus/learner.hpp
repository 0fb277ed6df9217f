#pragma once
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "chorus/critic.hpp"
#include "chorus/policy.hpp"
#include "chorus/transition.hpp"

namespace chorus {

/// Which transitions a learner learns from.
enum class LearnerMode {
  kOffPolicy,  ///< every transition, importance-weighted (the paper's method)
  kOnPolicy,   ///< only those its own policy chose; trace reset at every discontinuity
};
/// How θ moves along the averaged update.
enum class StepRule {
  kNormalized,  ///< θ += α Δθ̄ / |Δθ̄|₁ (paper §3.1; skipped when |Δθ̄|₁ = 0)
  kPlain,       ///< θ += α Δθ̄ (variant)
};
/// The reinforcement baseline b.
enum class BaselineKind {
  kConstant,  ///< b = baseline_value (default 0)
  kAverage,   ///< b = exponential running average of this task's reward, rate baseline_rate
};

/// The mean square v_i of the RMSProp actor step (LearnerOptions::actor_rms).
enum class RmsMoment {
  kPlain,     ///< v_i ← d v_i + (1 − d) g²: every step of the stream counts fully
  kWeighted,  ///< v_i ← (1 − (1 − d) ρ̄) v_i + (1 − d) g² / ρ̄: each step counts by its weight ρ̄
};

/// What drives the policy step.
enum class Estimator {
  kReinforce,  ///< the paper's Figure 1: the reward r − b, with the traces L, ē and Δθ̄
  kCritic,     ///< off-policy differential actor-critic: the TD error δ of a per-task critic
  kExpected,   ///< expected policy gradient: ∂/∂θ E_π[Q(s, a)] of a per-task action-value critic
};

/// Options of one task learner. Defaults are the paper's maze settings.
struct LearnerOptions {
  double gamma = 0.9;              ///< discount factor γ, in [0, 1)
  double alpha = 0.01;             ///< step size α, >= 0 (0 freezes θ: traces only)
  BaselineKind baseline = BaselineKind::kConstant;
  double baseline_value = 0.0;     ///< b for kConstant, initial b for kAverage
  double baseline_rate = 0.001;    ///< running-average rate for kAverage, in (0, 1]
  double truncate = 0.0;           ///< > 0: importance weight truncated to min(ρ, truncate); 0 = off
  StepRule step = StepRule::kNormalized;
  LearnerMode mode = LearnerMode::kOffPolicy;
  Estimator estimator = Estimator::kReinforce;
  CriticOptions critic;            ///< kCritic: the critic's β, η and λ
  double actor_lambda = 0.0;       ///< kCritic: decay λ_θ of the actor's trace, in [0, 1]
  /// kCritic: > 0 scales the actor step per parameter, RMSProp-style, with this decay d of the
  /// mean square: g = δ z_θ,i,  v_i ← d v_i + (1 − d) g²,  θ_i += α g / (√v_i + ε). 0 = off.
  double actor_rms = 0.0;
  double actor_rms_eps = 1e-8;     ///< kCritic with actor_rms > 0: ε of the RMSProp step, > 0
  /// kCritic with actor_rms > 0: how v_i averages. kWeighted is the importance-weighted moving
  /// average of the target policy's (g / ρ̄)², so steps another policy chose (ρ̄ ≈ 0) neither
  /// shrink v nor get normalized up to full size; it needs truncation with (1 − d) c ≤ 1.
  /// Unused while actor_rms = 0.
  RmsMoment actor_rms_moment = RmsMoment::kPlain;
  /// kCritic: τ > 0 decays the actor's step size with the stream steps t this learner has
  /// processed (trained or, on-policy, skipped): α_t = α / (1 + t / τ). 0 = off (α_t = α).
  double alpha_decay = 0.0;
  /// kCritic: the actor step size of the policy's state-independent parameters
  /// (Policy::state_independent_begin(), the crawler's σ, which every step touches) is this
  /// times α_t, in (0, 1]. 1 = as every other parameter.
  double sigma_alpha_scale = 1.0;
  /// kCritic with actor_rms > 0: ε of the RMSProp step for those parameters, > 0; 0 = actor_rms_eps.
  double sigma_rms_eps = 0.0;
  /// kCritic, off-policy: the eligibility ∇ln π of a step another policy chose (the transition's
  /// behavior_policy is not this task) enters the actor's trace times κ, in [0, 1]. The critic
  /// learns from every step alike. 1 = every step alike; 0 = the actor learns from its own
  /// steps only, and the shared stream reaches it through the critic.
  double other_policy_scale = 1.0;
  /// kCritic and kExpected, off-policy: the actor's step taken at a step another policy chose is
  /// this times α_t, in [0, 1], after the RMSProp normalization (which undoes a scaled
  /// eligibility within its time constant, so other_policy_scale barely bites with it); with
  /// kExpected, 0 skips the actor's step at the other policy's states (Q still learns there).
  /// 1 = every step alike.
  double other_step_scale = 1.0;
  /// kCritic and kExpected: the stream step t (as for alpha_decay) from which other_step_scale
  /// applies; before it every step is alike. 0 = from the start.
  double other_step_from = 0.0;
  /// kCritic and kExpected: at stream step t = sigma_lift_at (> 0; 0 = off), once, every spread
  /// of the policy's state-independent parameters (the crawler's σ) below sigma_lift_to is raised
  /// to it (Policy::widen_params with that floor): exploration again after the policy committed.
  double sigma_lift_at = 0.0;
  /// The σ of that lift, a share of each action's width, in (0, 0.5].
  double sigma_lift_to = 0.05;
  std::string preset = "paper";    ///< the preset these options started from (a record only)

  /// Throws InputError naming the first value out of range.
  void validate() const;
  /// One-line description of the variant, e.g. "offpolicy normalized b=constant(0) truncate=off".
  std::string describe() const;
};

LearnerMode parse_learner_mode(const std::string& text);   ///< "offpolicy" | "onpolicy"
StepRule parse_step_rule(const std::string& text);         ///< "normalized" | "plain"
BaselineKind parse_baseline(const std::string& text);      ///< "constant" | "average"
Estimator parse_estimator(const std::string& text);        ///< "reinforce" | "critic"
RmsMoment parse_rms_moment(const std::string& text);       ///< "plain" | "weighted"
const char* to_string(RmsMoment moment);                   ///< inverse of parse_rms_moment
const char* to_string(Estimator estimator);                ///< inverse of parse_estimator
const char* to_string(LearnerMode mode);                   ///< inverse of parse_learner_mode
const char* to_string(StepRule rule);                      ///< inverse of parse_step_rule
const char* to_string(BaselineKind kind);                  ///< inverse of parse_baseline

/// Counters of a learner, cumulative since construction.
struct LearnerCounters {
  std::uint64_t transitions_seen = 0;     ///< steps received (valid batches)
  std::uint64_t steps_trained = 0;        ///< steps that went through the update rule
  std::uint64_t steps_skipped_other = 0;  ///< on-policy mode: steps chosen by another policy
  std::uint64_t trace_resets = 0;         ///< every reset of L and ē, whatever the cause
  std::uint64_t gaps = 0;                 ///< sequence gaps detected
  std::uint64_t steps_missed = 0;         ///< steps lost in those gaps
  std::uint64_t duplicates = 0;           ///< steps received again (already seen), skipped
  std::uint64_t epoch_changes = 0;        ///< new actor or actor epoch seen
  std::uint64_t bad_batches = 0;          ///< batches refused by validation
  std::uint64_t nonfinite_updates = 0;    ///< updates refused because a value was not finite
};

/// Importance-weight statistics over a window of steps (see Learner::take_window()).
struct WeightWindow {
  std::uint64_t steps = 0;
  double sum_rho = 0.0;
  double sum_rho_sq = 0.0;
  double max_rho = 0.0;
  double sum_reward = 0.0;
  /// Mean importance weight of the window (0 when empty).
  double mean_rho() const { return steps ? sum_rho / static_cast<double>(steps) : 0.0; }
  /// Kish effective sample size (Σρ)² / Σρ² of the window.
  double effective_sample_size() const { return sum_rho_sq > 0 ? sum_rho * sum_rho / sum_rho_sq : 0.0; }
  /// Average reward per step of this task over the window.
  double mean_reward() const { return steps ? sum_reward / static_cast<double>(steps) : 0.0; }
};

/// Everything a Learner needs to resume exactly where it stopped (see checkpoint.hpp).
struct LearnerState {
  std::vector<double> theta;
  std::vector<double> trace;
  std::vector<double> averaged_update;
  double likelihood_ratio = 0.0;
  double baseline = 0.0;
  bool own_stream_broken = false;
  bool have_stream = false;
  std::uint64_t actor_id = 0;
  std::uint32_t epoch = 0;
  std::uint64_t next_seq = 0;
  LearnerCounters counters;
  // kCritic only (empty otherwise):
  CriticState critic;                   ///< the critic's w, z and r̄
  std::vector<double> actor_trace;      ///< z_θ (empty while λ_θ = 0)
  std::vector<double> actor_rms;        ///< RMSProp mean squares v (empty while actor_rms = 0)
  bool have_pending = false;            ///< a step waits for its successor state
  std::vector<std::uint32_t> pending_index;  ///< its eligibility's non-zeros, then ...
  std::vector<double> pending_value;
  std::vector<std::uint32_t> pending_feature_index;  ///< ... its critic features
  std::vector<double> pending_feature_value;
  double pending_rho = 0.0;             ///< its truncated importance weight
  double pending_reward = 0.0;          ///< its reward
  double pending_step_scale = 1.0;      ///< its step's factor (other_step_scale or 1)
  std::vector<double> pending_action_features;  ///< kExpected: its action features ψ(a)
};

/// A step of the critic estimator that waits for its successor state s′ (δ needs v(s′)).
struct PendingStep {
  bool active = false;
  SparseGradient eligibility;  ///< ∂ ln π(a|s) / ∂θ at the θ that weighed it
  SparseGradient features;     ///< x(s)
  double rho = 0.0;            ///< ρ̄ = min(ρ, c)
  double reward = 0.0;         ///< r_j of the step
  double step_scale = 1.0;     ///< the actor's step factor: other_step_scale when another policy chose it
  std::vector<double> action_features;  ///< kExpected: ψ(a) of the step's action
};

/// The per-stream part of a Learner's state: what belongs to one actor's Markov chain, not to
/// the task (docs/fleet.md). θ, the baseline, the critic's w and r̄ and the RMSProp mean squares
/// are the task's and stay in the Learner. FleetLearner parks one of these per idle stream.
struct StreamTraces {
  std::vector<double> trace;            ///< ē / trace_scale
  double trace_scale = 1.0;
  std::vector<double> update;           ///< Δθ̄ / update_scale
  double update_scale = 1.0;
  double update_norm = 0.0;             ///< |update|₁
  double likelihood_ratio = 0.0;        ///< L
  bool own_stream_broken = false;       ///< on-policy: another policy acted since our last step
  bool have_stream = false;             ///< false: the next batch starts the stream (no reset)
  std::uint64_t actor_id = 0;
  std::uint32_t epoch = 0;
  std::uint64_t next_seq = 0;           ///< the stream's next expected sequence number
  std::vector<double> critic_trace;     ///< kCritic: the critic's z
  std::vector<double> actor_trace;      ///< kCritic: z_θ
  PendingStep pending;                  ///< kCritic: the stream's step waiting for its s′
};

/// The learner of the paper's Figure 1 for one task j, per step t with π'_t from the stream:
///   ρ = π_j(a|s) / π'_t,  e = ∂ ln π_j(a|s) / ∂θ,
///   L = (1 + γL) ρ,  ē = L e + γ ρ ē,  Δθ = (r_j − b) ē,  Δθ̄ = Δθ + γ Δθ̄,
///   θ += α Δθ̄ / |Δθ̄|₁ (or the plain variant).
/// Storage is contiguous and allocated once; no step allocates. Steps with r_j = b (most of
/// them: goals are rare) cost O(non-zeros of e), not O(|θ|): ē and Δθ̄ are kept as a scale
/// times a vector, and while Δθ̄'s direction is unchanged θ's steps along it are summed in one
/// scalar and applied to an entry when a policy reads it. A step with r_j ≠ b is two dense
/// passes. The in-process runner and the learner process both use this class, so the same
/// stream gives bit-for-bit the same θ.
/// With Estimator::kCritic (docs/learning.md) the step of s_t is taken when s_{t+1} arrives:
///   δ = r − r̄ + v(s_{t+1}) − v(s_t) (DifferentialCritic, updated with ρ̄ = min(ρ, c)),
///   z_θ ← ρ̄ (λ_θ z_θ + ∂ ln π(a_t|s_t)/∂θ),  θ ← θ + α δ z_θ
/// (or, with actor_rms = d > 0, per entry with g = δ z_θ,i ≠ 0: v_i ← d v_i + (1 − d) g², or
/// with RmsMoment::kWeighted v_i ← (1 − (1 − d) ρ̄) v_i + (1 − d) g² / ρ̄, then
/// θ_i += α g / (√v_i + ε); entries with g = 0 keep θ_i and v_i). On the policy's
/// state-independent tail (the crawler's σ) α is sigma_alpha_scale · α and ε sigma_rms_eps.
/// A trace reset (gap, new epoch, on-policy hand-over) also drops the waiting step.
/// With Estimator::kExpected (docs/learning.md, "The expected estimator") no importance weight
/// enters: an ActionValueCritic Q(s, a) learns by expected SARSA from every step it trains on,
/// and at each such step's state s the actor steps along ∂/∂θ E_{a∼π(·|s)}[Q(s, a)]
/// (Policy::expected_gradient), plain or RMSProp as above, α_t and the σ scale as above.
class Learner {
 public:
  /// A learner for reward channel `task` (of `num_rewards`) with policy `policy`, which must
  /// outlive it. Throws InputError on bad options.
  Learner(const Policy& policy, std::size_t task, std::size_t num_rewards, LearnerOptions options);

  /// Consumes a batch: validates it against `shape` (refused batches are counted, θ untouched), detects a new
  /// actor or epoch and sequence gaps (trace reset, counted), skips steps already seen, then
  /// learns from each step in order. Returns the validation result.
  BatchProblem consume(const TransitionBatch& batch, const EnvShape& shape);

  /// Validates a batch against `shape`, counting a refused one (bad_batches). consume() is
  /// check() followed by consume_steps() over the whole batch.
  BatchProblem check(const TransitionBatch& batch, const EnvShape& shape);
  /// Learns from steps [begin, end) of a batch check() accepted, with the sequence bookkeeping
  /// of consume() (step i has sequence number first_seq + i). Lets a caller stop between
  /// steps (e.g. to evaluate at a step count) without copying the batch or validating it again.
  void consume_steps(const TransitionBatch& batch, std::size_t begin, std::size_t end);

  /// Learns from one step (no sequence bookkeeping). `behavior_prob` must be > 0.
  void step(const double* obs, const double* action, double behavior_prob, const double* rewards,
            std::int32_t behavior_policy);

  /// Sets L and ē to zero (Δθ̄ and θ are kept) and counts it.
  void reset_trace();

  /// Current parameters θ: a copy made on demand, O(|θ|). Reading it changes nothing, so
  /// when and how often θ is read never alters the numbers of later steps.
  const std::vector<double>& theta() const;
  /// The learner's own θ storage (it never moves). Exact only where sync_params_at() last
  /// brought it up to date: for an actor that samples from the learner's live θ in process.
  const double* live_params() const { return theta_.data(); }
  /// Brings up to date the entries of the live θ that π(·|obs) reads. O(support). The learner
  /// does the same at the start of each step, so calling it for the step's observation
  /// changes no number.
  void sync_params_at(const double* obs) const;
  /// Replaces θ (e.g. from a checkpoint); size must match.
  void set_theta(const std::vector<double>& theta);
  /// Eligibility trace ē (a copy made on demand).
  const std::vector<double>& trace() const;
  /// Averaged update Δθ̄ (a copy made on demand).
  const std::vector<double>& averaged_update() const;
  /// Accumulated likelihood ratio L.
  double likelihood_ratio() const { return likelihood_ratio_; }
  /// Current baseline b.
  double baseline() const { return baseline_; }
  /// Importance weight ρ of the last step trained.
  double last_rho() const { return last_rho_; }
  /// Task index (reward channel) of this learner.
  std::size_t task() const { return task_; }
  /// Options in force.
  const LearnerOptions& options() const { return options_; }
  /// Counters since construction.
  const LearnerCounters& counters() const { return counters_; }
  /// Counts a batch refused by a validation done once for several learners of one stream
  /// (what check() counts when it refuses one).
  void count_refused() { ++counters_.bad_batches; }
  /// Sequence number the learner expects next (0 before any batch).
  std::uint64_t next_seq() const { return next_seq_; }
  /// Returns the importance-weight window since the previous call and starts a new one.
  WeightWindow take_window();
  /// A copy of the complete state (for checkpoints).
  LearnerState state() const;
  /// Resumes from `state`; throws InputError when its vector sizes do not fit this policy.
  void restore(const LearnerState& state);

  /// Traces of a stream not begun: zero, sized for this learner (capacity reserved, so
  /// swapping them in allocates nothing later).
  StreamTraces fresh_stream() const;
  /// Exchanges the learner's per-stream state with `other` (θ's pending steps along the old
  /// Δθ̄ are applied first). The shared state (θ, baseline, critic w and r̄, counters) stays.
  void swap_stream(StreamTraces& other);

 private:
  void train(const double* obs, const double* action, double behavior_prob, double reward, bool other_policy);
  void train_dense(double likelihood, double decay, double advantage);
  void train_critic(const double* obs, double rho, double reward, double step_scale);
  void set_up_expected();  // the constructor's part for kExpected
  void train_expected(const double* obs, const double* action, double rho, double reward, double step_scale);
  void close_waiting(const double* next_obs);  // the waiting step's successor state is next_obs
  void close_expected(const double* next_obs);  // kExpected: Q's update for the waiting step
  void expected_actor_step(const double* obs, double step_scale);  // kExpected: θ along ∂/∂θ E_π[Q(obs, a)], α_t times step_scale
  void close_pending();  // δ with x(s′) in features_, then the critic and actor steps
  void rms_step(double delta);  // the actor step of close_pending() with actor_rms > 0
  double actor_step_size() const;  // α_t: α, or α / (1 + t / τ) with alpha_decay τ > 0
  double other_step_factor() const;  // other_step_scale once t ≥ other_step_from, else 1
  double stream_steps() const;       // t: the stream steps this learner has processed
  void scale_sigma_step(double step);  // θ_i += (s − 1) step z_θ,i on the σ tail: its step is s α_t δ z_θ
  void restore_critic(const LearnerState& state);
  void count_trained(double rho, double reward);
  void materialize_theta();
  void clear_averaged_update();

  const Policy& policy_;
  // policy_ when it is the tabular softmax, else null: calls through it are direct and inline.
  const TabularSoftmaxPolicy* tabular_ = nullptr;
  std::size_t task_;
  std::size_t num_rewards_;
  LearnerOptions options_;
  // θ = theta_ + (pending_steps_ − synced_at_[i]) · update_[i], entry by entry.
  mutable std::vector<double> theta_;
  mutable std::vector<double> synced_at_;
  double pending_steps_ = 0.0;
  // ē = trace_scale_ · trace_,  Δθ̄ = update_scale_ · update_,  update_norm_ = |update_|₁.
  std::vector<double> trace_;
  double trace_scale_ = 1.0;
  std::vector<double> update_;
  double update_scale_ = 1.0;
  double update_norm_ = 0.0;
  mutable std::vector<double> theta_copy_;
  mutable std::vector<double> trace_copy_;
  mutable std::vector<double> update_copy_;
  mutable std::vector<std::uint32_t> support_;
  SparseGradient eligibility_;
  double likelihood_ratio_ = 0.0;
  double baseline_ = 0.0;
  double last_rho_ = 0.0;
  bool own_stream_broken_ = false;  // on-policy: another policy acted since our last step
  bool have_stream_ = false;
  std::uint64_t actor_id_ = 0;
  std::uint32_t epoch_ = 0;
  std::uint64_t next_seq_ = 0;
  LearnerCounters counters_;
  WeightWindow window_;
  // kCritic: the critic, the actor's trace z_θ, the step waiting for s′, x(s) of this step.
  std::optional<DifferentialCritic> critic_;
  std::vector<double> actor_trace_;
  std::vector<double> actor_rms_;  // RMSProp mean squares v_i (kCritic with actor_rms > 0)
  std::size_t sigma_begin_;         // policy_.state_independent_begin(): the σ tail of θ
  PendingStep pending_;
  SparseGradient features_;
  // kExpected: the action-value critic, its coefficients at s and s′, E_π[ψ] at s′, the gradient.
  std::optional<ActionValueCritic> action_critic_;
  std::vector<double> coeffs_;
  std::vector<double> expected_features_;
  SparseGradient gradient_;
};

}  // namespace chorus
