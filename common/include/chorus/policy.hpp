#pragma once
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "chorus/demand.hpp"
#include "chorus/random.hpp"

namespace chorus {

/// A sparse gradient with preallocated storage: `count` pairs (index[i], value[i]).
/// Policies write their eligibility ∂ ln π / ∂θ here without allocating.
struct SparseGradient {
  std::vector<std::uint32_t> index;
  std::vector<double> value;
  std::size_t count = 0;

  /// Reserves room for `capacity` non-zeros; call once before the hot loop.
  void reserve(std::size_t capacity) {
    index.resize(capacity);
    value.resize(capacity);
    count = 0;
  }
  /// Appends one non-zero (the caller guarantees capacity).
  void push(std::uint32_t i, double v) {
    index[count] = i;
    value[count] = v;
    ++count;
  }
};

/// The action of a categorical draw: the first a with u < probs[0] + ... + probs[a], for `u`
/// uniform in [0, 1). If rounding leaves u above the last partial sum, the last action that
/// has probability (never one whose probability underflowed to 0).
std::size_t draw_categorical(const double* probs, std::size_t n, double u);

/// How a behavior widens a followed policy's state-independent spread (--behavior-widen,
/// --behavior-sigma-floor): σ → max(factor · σ, floor · width), within the parameterization's cap.
struct BehaviorSpread {
  double factor = 1.0;  ///< σ's multiplier, >= 1
  double floor = 0.0;   ///< least σ, as a share of the action's width, in [0, 0.5]
  /// Share of the steps drawn from the widened policy, in (0, 1]; the others come from the
  /// followed policy itself, and the published density is the mixture's. 1 widens every step.
  double share = 1.0;
  /// True when the behavior is the followed policy itself (factor 1, floor 0).
  bool identity() const { return factor == 1.0 && floor == 0.0; }
};

/// A parameterized stochastic policy π(a | s; θ). Parameters live outside the policy (one
/// Policy object serves every task's θ), so a policy is stateless and thread-compatible.
class Policy {
 public:
  virtual ~Policy() = default;
  /// Length of θ.
  virtual std::size_t num_params() const = 0;
  /// Upper bound on the non-zeros of one eligibility vector.
  virtual std::size_t max_eligibility_nonzeros() const = 0;
  /// Draws an action for `obs` into `action` and returns ln π(action | obs) (log probability
  /// for discrete actions, log density of the unclipped sample for continuous ones).
  virtual double sample(const double* theta, const double* obs, Rng& rng, double* action) const = 0;
  /// ln π(action | obs; θ).
  virtual double log_prob(const double* theta, const double* obs, const double* action) const = 0;
  /// ln π(action | obs; θ) and, into `eligibility`, its gradient ∂ ln π / ∂θ (overwritten).
  virtual double log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                          SparseGradient& eligibility) const = 0;
  /// π(action | obs; θ) itself (probability, or density for continuous actions) and, into
  /// `eligibility`, ∂ ln π / ∂θ. The default is exp of log_prob_and_eligibility(); a policy
  /// overrides it when the probability is cheaper to compute directly.
  virtual double prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                      SparseGradient& eligibility) const {
    return std::exp(log_prob_and_eligibility(theta, obs, action, eligibility));
  }
  /// Indices of θ that π(·|obs) depends on, into `indices` (overwritten). The default is all
  /// of θ; policies whose probabilities read few parameters say which.
  virtual void param_support(const double* obs, std::vector<std::uint32_t>& indices) const;
  /// The initial parameters (θ = 0 unless a policy says otherwise).
  virtual std::vector<double> initial_params() const { return std::vector<double>(num_params(), 0.0); }
  /// Length of the feature vector x(s) a linear critic of this policy learns on (0: none).
  virtual std::size_t num_value_features() const { return 0; }
  /// Upper bound on the non-zeros of one value_features() vector.
  virtual std::size_t max_value_features() const { return 0; }
  /// Writes the critic features x(obs) into `features` (overwritten; reserve
  /// max_value_features() first). The default has none.
  virtual void value_features(const double* /*obs*/, SparseGradient& features) const { features.count = 0; }
  /// First index of θ's state-independent tail: entries [this, num_params()) are read for every
  /// observation (the Gaussian policy's σ parameters), so every step's eligibility touches them.
  /// num_params() (the default) when there are none.
  virtual std::size_t state_independent_begin() const { return num_params(); }
  /// Widens a behavior's copy of θ in place: the policy's state-independent spread scaled by
  /// `spread.factor` (>= 1) and raised to `spread.floor` as far as its parameterization allows,
  /// every other entry unchanged, so that sample() on the result draws from the widened
  /// distribution and returns its log density (BehaviorActor::widen_behavior). The identity
  /// spread changes nothing. The default (discrete policies: the tabular softmax has no spread
  /// parameter) leaves θ unchanged at any spread.
  virtual void widen_params(double* /*theta*/, const BehaviorSpread& /*spread*/) const {}
  /// Length m of the action features ψ(a) of an action-value critic
  /// Q(s, a) = Σ_k Σ_n x_k(s) W_kn ψ_n(a) (x: value_features(); --estimator expected). 0 (the
  /// default): the policy has none, and that estimator refuses it.
  virtual std::size_t num_action_features() const { return 0; }
  /// Writes ψ(action) (num_action_features() values) into `out`.
  virtual void action_features(const double* /*action*/, double* /*out*/) const {}
  /// Writes E_{a∼π(·|obs; θ)}[ψ(a)] (num_action_features() values) into `out`.
  virtual void expected_action_features(const double* /*theta*/, const double* /*obs*/, double* /*out*/) const {}
  /// Writes into `gradient` (overwritten; at most max_eligibility_nonzeros() non-zeros) the
  /// gradient ∂/∂θ of Σ_n coeffs_n E_{a∼π(·|obs; θ)}[ψ_n(a)]: with coeffs_n = Σ_k x_k W_kn it is
  /// the all-action policy gradient ∂/∂θ E_π[Q(s, a)] at s = obs.
  virtual void expected_gradient(const double* /*theta*/, const double* /*obs*/, const double* /*coeffs*/,
                                 SparseGradient& gradient) const {
    gradient.count = 0;
  }
};

/// Tabular softmax policy (paper §4.1): P(a_i | s) = exp θ_i(s) / Σ_k exp θ_k(s), with
/// θ laid out row-major as θ[s * num_actions + a]. The observation is the state index.
class TabularSoftmaxPolicy final : public Policy {
 public:
  /// A policy over `num_states` states and `num_actions` (>= 1) actions.
  TabularSoftmaxPolicy(std::size_t num_states, std::size_t num_actions);
  std::size_t num_params() const override { return num_states_ * num_actions_; }
  std::size_t max_eligibility_nonzeros() const override { return num_actions_; }
  double sample(const double* theta, const double* obs, Rng& rng, double* action) const override;
  double log_prob(const double* theta, const double* obs, const double* action) const override;
  double log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                  SparseGradient& eligibility) const override;
  /// P(action | obs) as exp(θ_a − max) / Σ exp(θ_k − max), with no ln/exp round trip; inline,
  /// so a caller holding the concrete type (the learner's hot loop) pays no virtual call.
  double prob_and_eligibility(const double* theta, const double* obs, const double* action,
                              SparseGradient& eligibility) const override {
    const auto chosen = static_cast<std::size_t>(action[0]);
    CHORUS_DEMAND(chosen < num_actions_, "action index outside the policy's actions");
    double shifted_chosen = 0.0, weight_chosen = 0.0;
    const double total = softmax_eligibility(theta, obs, chosen, eligibility, shifted_chosen, weight_chosen);
    return weight_chosen / total;
  }
  void param_support(const double* obs, std::vector<std::uint32_t>& indices) const override;
  /// Critic features: the one-hot state (num_states features).
  std::size_t num_value_features() const override { return num_states_; }
  std::size_t max_value_features() const override { return 1; }
  void value_features(const double* obs, SparseGradient& features) const override {
    features.count = 0;
    features.push(static_cast<std::uint32_t>(state_of(obs)), 1.0);
  }

  /// Action features: the one-hot action (Q is tabular, one value per state and action).
  std::size_t num_action_features() const override { return num_actions_; }
  void action_features(const double* action, double* out) const override;
  /// E_π[ψ(a)]: the action probabilities of obs's state.
  void expected_action_features(const double* theta, const double* obs, double* out) const override;
  /// ∂/∂θ_k(s) Σ_b c_b P(b|s) = P(k|s) (c_k − Σ_b c_b P(b|s)), on obs's row.
  void expected_gradient(const double* theta, const double* obs, const double* coeffs,
                         SparseGradient& gradient) const override;

  /// Writes the action probabilities of `state` (num_actions doubles) into `probs`.
  void probabilities(const double* theta, std::size_t state, double* probs) const;
  /// First index of the row of θ that π(·|obs) reads: [row_begin(obs), row_begin(obs) + num_actions()).
  std::size_t row_begin(const double* obs) const { return state_of(obs) * num_actions_; }
  /// Number of states.
  std::size_t num_states() const { return num_states_; }
  /// Number of actions.
  std::size_t num_actions() const { return num_actions_; }

 private:
  static constexpr std::size_t kMaxActions = 64;  // bound of the stack buffers of the hot paths
  std::size_t state_of(const double* obs) const {
    const auto state = static_cast<std::size_t>(obs[0]);
    CHORUS_DEMAND(state < num_states_, "state index outside the policy's states");
    return state;
  }
  /// Writes exp(θ_k − m) of obs's row into `shifted` (num_actions values), sets m = max_k θ_k,
  /// and returns Σ_k exp(θ_k − m): the shared, overflow-free core of every softmax path.
  double shifted_exponentials(const double* row, double* shifted, double& max_theta) const {
    std::size_t arg_max = 0;
    for (std::size_t a = 1; a < num_actions_; ++a)
      if (row[a] > row[arg_max]) arg_max = a;
    max_theta = row[arg_max];
    double total = 0.0;
    for (std::size_t a = 0; a < num_actions_; ++a) {
      shifted[a] = a == arg_max ? 1.0 : std::exp(row[a] - max_theta);  // exp(0) = 1 exactly: one exp saved
      total += shifted[a];
    }
    return total;
  }
  /// Writes the eligibility [k = chosen] − P(a_k|s) of `chosen` at obs's state, sets
  /// `shifted_chosen` = θ_chosen − max_k θ_k and `weight_chosen` = exp(shifted_chosen), and
  /// returns Σ_k exp(θ_k − max_k θ_k).
  double softmax_eligibility(const double* theta, const double* obs, std::size_t chosen, SparseGradient& eligibility,
                             double& shifted_chosen, double& weight_chosen) const {
    const std::size_t base = row_begin(obs);
    double shifted[kMaxActions];
    double max_theta = 0.0;
    const double total = shifted_exponentials(theta + base, shifted, max_theta);
    const double inv_total = 1.0 / total;
    // ∂ ln P(a_i|s) / ∂θ_k(s) = [k == i] − P(a_k|s)
    eligibility.count = num_actions_;
    for (std::size_t a = 0; a < num_actions_; ++a) {
      eligibility.index[a] = static_cast<std::uint32_t>(base + a);
      eligibility.value[a] = (a == chosen ? 1.0 : 0.0) - shifted[a] * inv_total;
    }
    shifted_chosen = theta[base + chosen] - max_theta;
    weight_chosen = shifted[chosen];
    return total;
  }
  std::size_t num_states_;
  std::size_t num_actions_;
};

}  // namespace chorus
