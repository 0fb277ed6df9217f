#include "chorus/learner.hpp"

#include <cmath>
#include <sstream>

#include "chorus/config_fields.hpp"
#include "chorus/demand.hpp"
#include "chorus/environment.hpp"

namespace chorus {

void LearnerOptions::validate() const {
  check_range("--gamma", gamma, 0.0, 1.0, RangeEnds::kOpenHigh);
  check_range("--alpha", alpha, 0.0, kNoMax);
  if (!std::isfinite(baseline_value)) throw InputError("--baseline-value must be finite");
  check_range("--baseline-rate", baseline_rate, 0.0, 1.0, RangeEnds::kOpenLow);
  check_range("--truncate", truncate, 0.0, kNoMax, RangeEnds::kClosed, "(0 = off)");
  check_range("--actor-lambda", actor_lambda, 0.0, 1.0);
  check_range("--actor-rms", actor_rms, 0.0, 1.0, RangeEnds::kOpenHigh, "(0 = off)");
  check_range("--actor-rms-eps", actor_rms_eps, 0.0, kNoMax, RangeEnds::kOpenLow);
  check_range("--alpha-decay", alpha_decay, 0.0, kNoMax, RangeEnds::kClosed, "(0 = off)");
  check_range("--sigma-alpha-scale", sigma_alpha_scale, 0.0, 1.0, RangeEnds::kOpenLow);
  check_range("--sigma-rms-eps", sigma_rms_eps, 0.0, kNoMax, RangeEnds::kClosed, "(0 = --actor-rms-eps)");
  check_range("--other-policy-scale", other_policy_scale, 0.0, 1.0);
  check_range("--other-step-scale", other_step_scale, 0.0, 1.0);
  check_range("--other-step-from", other_step_from, 0.0, kNoMax, RangeEnds::kClosed, "(0 = from the start)");
  check_range("--sigma-lift-at", sigma_lift_at, 0.0, kNoMax, RangeEnds::kClosed, "(0 = off)");
  if (sigma_lift_at != std::floor(sigma_lift_at)) {  // the lift waits for t == T exactly
    std::ostringstream text;
    text << "--sigma-lift-at " << sigma_lift_at << " is not a whole stream step";
    throw InputError(text.str());
  }
  check_range("--sigma-lift-to", sigma_lift_to, 0.0, 0.5, RangeEnds::kOpenLow);
  if (actor_rms_moment == RmsMoment::kWeighted && actor_rms > 0.0) {  // without RMSProp it is unused
    if (!(truncate > 0.0 && (1.0 - actor_rms) * truncate <= 1.0))
      throw InputError("--actor-rms-moment weighted needs truncated weights with (1 - actor-rms) * truncate <= 1 "
                       "(truncate " + std::to_string(truncate) + ", actor-rms " + std::to_string(actor_rms) + ")");
  }
  if (estimator != Estimator::kReinforce) DifferentialCritic::validate(critic);
}

std::string LearnerOptions::describe() const {
  std::ostringstream out;
  if (estimator != Estimator::kReinforce) {
    out << to_string(mode) << " estimator=" << to_string(estimator) << " alpha=" << alpha;
    if (estimator == Estimator::kCritic) out << " actor_lambda=" << actor_lambda;
    out << " critic_step=" << critic.step << " rate_ratio=" << critic.rate_ratio;
    out << " critic_lambda=" << critic.lambda;
    out << " truncate=";
    if (truncate > 0)
      out << truncate;
    else
      out << "off";
    if (actor_rms > 0) out << " actor_rms=" << actor_rms << " actor_rms_eps=" << actor_rms_eps;
    if (actor_rms > 0 && actor_rms_moment != RmsMoment::kPlain) out << " actor_rms_moment=" << to_string(actor_rms_moment);
    if (alpha_decay > 0) out << " alpha_decay=" << alpha_decay;
    if (sigma_alpha_scale != 1.0) out << " sigma_alpha_scale=" << sigma_alpha_scale;
    if (actor_rms > 0 && sigma_rms_eps > 0) out << " sigma_rms_eps=" << sigma_rms_eps;
    if (other_policy_scale != 1.0) out << " other_policy_scale=" << other_policy_scale;
    if (other_step_scale != 1.0) out << " other_step_scale=" << other_step_scale;
    if (other_step_scale != 1.0 && other_step_from > 0) out << " other_step_from=" << other_step_from;
    if (sigma_lift_at > 0) out << " sigma_lift_at=" << sigma_lift_at << " sigma_lift_to=" << sigma_lift_to;
    return out.str();
  }
  out << to_string(mode) << " gamma=" << gamma << " alpha=" << alpha << " step=" << to_string(step)
      << " baseline=" << to_string(baseline) << "(";
  if (baseline == BaselineKind::kConstant)
    out << baseline_value;
  else
    out << "init=" << baseline_value << ",rate=" << baseline_rate;
  out << ") truncate=";
  if (truncate > 0)
    out << truncate;
  else
    out << "off";
  return out.str();
}

LearnerMode parse_learner_mode(const std::string& text) {
  if (text == "offpolicy") return LearnerMode::kOffPolicy;
  if (text == "onpolicy") return LearnerMode::kOnPolicy;
  throw InputError("unknown learner mode '" + text + "' (expected offpolicy or onpolicy)");
}
StepRule parse_step_rule(const std::string& text) {
  if (text == "normalized") return StepRule::kNormalized;
  if (text == "plain") return StepRule::kPlain;
  throw InputError("unknown step rule '" + text + "' (expected normalized or plain)");
}
BaselineKind parse_baseline(const std::string& text) {
  if (text == "constant") return BaselineKind::kConstant;
  if (text == "average") return BaselineKind::kAverage;
  throw InputError("unknown baseline '" + text + "' (expected constant or average)");
}
Estimator parse_estimator(const std::string& text) {
  if (text == "reinforce") return Estimator::kReinforce;
  if (text == "critic") return Estimator::kCritic;
  if (text == "expected") return Estimator::kExpected;
  throw InputError("unknown estimator '" + text + "' (expected reinforce, critic or expected)");
}
RmsMoment parse_rms_moment(const std::string& text) {
  if (text == "plain") return RmsMoment::kPlain;
  if (text == "weighted") return RmsMoment::kWeighted;
  throw InputError("unknown --actor-rms-moment '" + text + "' (expected plain or weighted)");
}
const char* to_string(RmsMoment moment) { return moment == RmsMoment::kPlain ? "plain" : "weighted"; }
const char* to_string(Estimator estimator) {
  if (estimator == Estimator::kReinforce) return "reinforce";
  return estimator == Estimator::kCritic ? "critic" : "expected";
}
const char* to_string(LearnerMode mode) { return mode == LearnerMode::kOffPolicy ? "offpolicy" : "onpolicy"; }
const char* to_string(StepRule rule) { return rule == StepRule::kNormalized ? "normalized" : "plain"; }
const char* to_string(BaselineKind kind) { return kind == BaselineKind::kConstant ? "constant" : "average"; }

Learner::Learner(const Policy& policy, std::size_t task, std::size_t num_rewards, LearnerOptions options)
    : policy_(policy), tabular_(dynamic_cast<const TabularSoftmaxPolicy*>(&policy)), task_(task), num_rewards_(num_rewards), options_(options),
      sigma_begin_(policy.state_independent_begin()) {
  options_.validate();
  if (task >= num_rewards)
    throw InputError("task index " + std::to_string(task) + " is out of range (expected < " +
                     std::to_string(num_rewards) + ")");
  theta_ = policy.initial_params();
  synced_at_.assign(theta_.size(), 0.0);
  trace_.assign(theta_.size(), 0.0);
  update_.assign(theta_.size(), 0.0);
  eligibility_.reserve(policy.max_eligibility_nonzeros());
  support_.reserve(theta_.size());
  baseline_ = options_.baseline_value;
  if (options_.estimator == Estimator::kCritic) {
    if (policy.num_value_features() == 0)
      throw InputError("--estimator critic needs critic features, and this environment's policy has none");
    critic_.emplace(policy.num_value_features(), options_.critic);
    if (options_.actor_lambda > 0.0) actor_trace_.assign(theta_.size(), 0.0);
    if (options_.actor_rms > 0.0) actor_rms_.assign(theta_.size(), 0.0);
    pending_.eligibility.reserve(policy.max_eligibility_nonzeros());
    pending_.features.reserve(policy.max_value_features());
    features_.reserve(policy.max_value_features());
  }
  if (options_.estimator == Estimator::kExpected) set_up_expected();
}

void Learner::set_up_expected() {
  const std::size_t m = policy_.num_action_features();
  if (policy_.num_value_features() == 0 || m == 0)
    throw InputError("--estimator expected needs critic and action features, and this environment's policy lacks them");
  action_critic_.emplace(policy_.num_value_features(), m, options_.critic);
  if (options_.actor_rms > 0.0) actor_rms_.assign(theta_.size(), 0.0);
  pending_.features.reserve(policy_.max_value_features());
  pending_.action_features.assign(m, 0.0);
  features_.reserve(policy_.max_value_features());
  coeffs_.assign(m, 0.0);
  expected_features_.assign(m, 0.0);
  gradient_.reserve(policy_.max_eligibility_nonzeros());
}

void Learner::set_theta(const std::vector<double>& theta) {
  if (theta.size() != theta_.size())
    throw InputError("parameter vector has " + std::to_string(theta.size()) + " values (expected " +
                     std::to_string(theta_.size()) + ")");
  theta_ = theta;
  pending_steps_ = 0.0;
  std::fill(synced_at_.begin(), synced_at_.end(), 0.0);
}

void Learner::materialize_theta() {
  if (pending_steps_ != 0.0) {
    const std::size_t n = theta_.size();
    for (std::size_t i = 0; i < n; ++i) theta_[i] += (pending_steps_ - synced_at_[i]) * update_[i];
    std::fill(synced_at_.begin(), synced_at_.end(), 0.0);
    pending_steps_ = 0.0;
  }
}

void Learner::sync_params_at(const double* obs) const {
  if (pending_steps_ == 0.0) return;
  // Local copies: a store to θ may not alias them, so the compiler keeps them in registers.
  const double pending = pending_steps_;
  double* __restrict theta = theta_.data();
  double* __restrict synced = synced_at_.data();
  const double* __restrict update = update_.data();
  const auto sync = [&](std::size_t i) {
    theta[i] += (pending - synced[i]) * update[i];
    synced[i] = pending;
  };
  if (tabular_ != nullptr) {  // the row of obs's state, without the virtual call
    const std::size_t begin = tabular_->row_begin(obs), end = begin + tabular_->num_actions();
    for (std::size_t i = begin; i < end; ++i) sync(i);
    return;
  }
  policy_.param_support(obs, support_);
  for (const std::uint32_t i : support_) sync(i);
}

const std::vector<double>& Learner::theta() const {
  theta_copy_.resize(theta_.size());
  for (std::size_t i = 0; i < theta_.size(); ++i)
    theta_copy_[i] = theta_[i] + (pending_steps_ - synced_at_[i]) * update_[i];
  return theta_copy_;
}

const std::vector<double>& Learner::trace() const {
  trace_copy_.resize(trace_.size());
  for (std::size_t i = 0; i < trace_.size(); ++i) trace_copy_[i] = trace_scale_ * trace_[i];
  return trace_copy_;
}

const std::vector<double>& Learner::averaged_update() const {
  update_copy_.resize(update_.size());
  for (std::size_t i = 0; i < update_.size(); ++i) update_copy_[i] = update_scale_ * update_[i];
  return update_copy_;
}

void Learner::clear_averaged_update() {
  materialize_theta();  // the pending steps run along the old Δθ̄
  std::fill(update_.begin(), update_.end(), 0.0);
  update_scale_ = 1.0;
  update_norm_ = 0.0;
}

void Learner::reset_trace() {
  likelihood_ratio_ = 0.0;
  std::fill(trace_.begin(), trace_.end(), 0.0);
  trace_scale_ = 1.0;
  if (critic_) {
    critic_->reset_trace();
    std::fill(actor_trace_.begin(), actor_trace_.end(), 0.0);
  }
  if (action_critic_) action_critic_->reset_trace();
  pending_.active = false;
  ++counters_.trace_resets;
}

WeightWindow Learner::take_window() {
  WeightWindow out = window_;
  window_ = WeightWindow{};
  return out;
}

LearnerState Learner::state() const {
  LearnerState out;
  out.theta = theta();
  out.trace = trace();
  out.averaged_update = averaged_update();
  out.likelihood_ratio = likelihood_ratio_;
  out.baseline = baseline_;
  out.own_stream_broken = own_stream_broken_;
  out.have_stream = have_stream_;
  out.actor_id = actor_id_;
  out.epoch = epoch_;
  out.next_seq = next_seq_;
  out.counters = counters_;
  if (critic_ || action_critic_) {
    out.critic = critic_ ? critic_->state() : action_critic_->state();
    out.pending_action_features = pending_.action_features;
    out.actor_trace = actor_trace_;
    out.actor_rms = actor_rms_;
    out.have_pending = pending_.active;
    const SparseGradient& e = pending_.eligibility;
    out.pending_index.assign(e.index.begin(), e.index.begin() + static_cast<std::ptrdiff_t>(e.count));
    out.pending_value.assign(e.value.begin(), e.value.begin() + static_cast<std::ptrdiff_t>(e.count));
    const SparseGradient& x = pending_.features;
    out.pending_feature_index.assign(x.index.begin(), x.index.begin() + static_cast<std::ptrdiff_t>(x.count));
    out.pending_feature_value.assign(x.value.begin(), x.value.begin() + static_cast<std::ptrdiff_t>(x.count));
    out.pending_rho = pending_.rho;
    out.pending_reward = pending_.reward;
    out.pending_step_scale = pending_.step_scale;
  }
  return out;
}

namespace {
/// Copies indices and values (equal lengths, at most the capacity) into a reserved SparseGradient.
void restore_sparse(const std::vector<std::uint32_t>& index, const std::vector<double>& value, std::size_t limit,
                    SparseGradient& out) {
  if (index.size() != value.size() || index.size() > out.index.size())
    throw InputError("learner state: a waiting step has " + std::to_string(index.size()) + " indices and " +
                     std::to_string(value.size()) + " values (expected equal counts, at most " +
                     std::to_string(out.index.size()) + ")");
  out.count = 0;
  for (std::size_t j = 0; j < index.size(); ++j) {
    if (index[j] >= limit) throw InputError("learner state: a waiting step's index " + std::to_string(index[j]) + " is out of range");
    out.push(index[j], value[j]);
  }
}
}  // namespace

void Learner::restore_critic(const LearnerState& state) {
  if (!critic_ && !action_critic_) {
    if (!state.critic.weights.empty())
      throw InputError("learner state holds a critic, and this learner's estimator is reinforce");
    return;
  }
  if (state.pending_action_features.size() != pending_.action_features.size())
    throw InputError("learner state has " + std::to_string(state.pending_action_features.size()) +
                     " action features of a waiting step (expected " +
                     std::to_string(pending_.action_features.size()) + ": a checkpoint of another estimator?)");
  pending_.action_features = state.pending_action_features;
  if (critic_)
    critic_->restore(state.critic);
  else
    action_critic_->restore(state.critic);
  if (state.actor_trace.size() != actor_trace_.size())
    throw InputError("learner state has an actor trace of " + std::to_string(state.actor_trace.size()) +
                     " values (expected " + std::to_string(actor_trace_.size()) + ")");
  actor_trace_ = state.actor_trace;
  if (state.actor_rms.size() != actor_rms_.size())
    throw InputError("learner state has " + std::to_string(state.actor_rms.size()) +
                     " RMSProp mean squares (expected " + std::to_string(actor_rms_.size()) + ")");
  actor_rms_ = state.actor_rms;
  pending_.active = state.have_pending;
  restore_sparse(state.pending_index, state.pending_value, theta_.size(), pending_.eligibility);
  restore_sparse(state.pending_feature_index, state.pending_feature_value, policy_.num_value_features(),
                 pending_.features);
  pending_.rho = state.pending_rho;
  pending_.reward = state.pending_reward;
  pending_.step_scale = state.pending_step_scale;
}

StreamTraces Learner::fresh_stream() const {
  StreamTraces out;
  out.trace.assign(trace_.size(), 0.0);
  out.update.assign(update_.size(), 0.0);
  if (critic_) {
    out.critic_trace.assign(critic_->state().trace.size(), 0.0);
    out.actor_trace.assign(actor_trace_.size(), 0.0);
    out.pending.eligibility.reserve(policy_.max_eligibility_nonzeros());
    out.pending.features.reserve(policy_.max_value_features());
  }
  if (action_critic_) {
    out.critic_trace.assign(action_critic_->state().trace.size(), 0.0);
    out.pending.features.reserve(policy_.max_value_features());
    out.pending.action_features.assign(pending_.action_features.size(), 0.0);
  }
  return out;
}

void Learner::swap_stream(StreamTraces& other) {
  CHORUS_DEMAND(other.trace.size() == trace_.size() && other.update.size() == update_.size() &&
                    other.actor_trace.size() == actor_trace_.size(),
                "swapped-in stream traces were made by fresh_stream() of this learner");
  materialize_theta();  // θ's pending steps run along this stream's Δθ̄
  trace_.swap(other.trace);
  std::swap(trace_scale_, other.trace_scale);
  update_.swap(other.update);
  std::swap(update_scale_, other.update_scale);
  std::swap(update_norm_, other.update_norm);
  std::swap(likelihood_ratio_, other.likelihood_ratio);
  std::swap(own_stream_broken_, other.own_stream_broken);
  std::swap(have_stream_, other.have_stream);
  std::swap(actor_id_, other.actor_id);
  std::swap(epoch_, other.epoch);
  std::swap(next_seq_, other.next_seq);
  if (critic_) critic_->swap_trace(other.critic_trace);
  if (action_critic_) action_critic_->swap_trace(other.critic_trace);
  actor_trace_.swap(other.actor_trace);
  std::swap(pending_, other.pending);
}

void Learner::restore(const LearnerState& state) {
  const std::size_t n = theta_.size();
  if (state.theta.size() != n || state.trace.size() != n || state.averaged_update.size() != n)
    throw InputError("learner state has " + std::to_string(state.theta.size()) + " parameters (expected " +
                     std::to_string(n) + " for this policy)");
  set_theta(state.theta);
  trace_ = state.trace;
  trace_scale_ = 1.0;
  update_ = state.averaged_update;
  update_scale_ = 1.0;
  update_norm_ = 0.0;
  for (double d : update_) update_norm_ += std::fabs(d);
  likelihood_ratio_ = state.likelihood_ratio;
  baseline_ = state.baseline;
  own_stream_broken_ = state.own_stream_broken;
  have_stream_ = state.have_stream;
  actor_id_ = state.actor_id;
  epoch_ = state.epoch;
  next_seq_ = state.next_seq;
  counters_ = state.counters;
  restore_critic(state);
}

BatchProblem Learner::check(const TransitionBatch& batch, const EnvShape& shape) {
  const BatchProblem problem = validate_batch(batch, shape);
  if (problem != BatchProblem::kOk) count_refused();
  return problem;
}

BatchProblem Learner::consume(const TransitionBatch& batch, const EnvShape& shape) {
  const BatchProblem problem = check(batch, shape);
  if (problem == BatchProblem::kOk) consume_steps(batch, 0, batch.size());
  return problem;
}

void Learner::consume_steps(const TransitionBatch& batch, std::size_t begin, std::size_t end) {
  const std::uint64_t first_seq = batch.first_seq + begin;
  if (!have_stream_ || batch.actor_id != actor_id_ || batch.epoch != epoch_) {
    if (have_stream_) {
      ++counters_.epoch_changes;
      reset_trace();
    }
    have_stream_ = true;
    actor_id_ = batch.actor_id;
    epoch_ = batch.epoch;
    next_seq_ = first_seq;
  }
  const std::size_t n = end - begin;
  std::size_t skip = 0;
  if (first_seq > next_seq_) {
    ++counters_.gaps;
    counters_.steps_missed += first_seq - next_seq_;
    reset_trace();
    next_seq_ = first_seq;
  } else if (first_seq < next_seq_) {
    skip = static_cast<std::size_t>(std::min<std::uint64_t>(n, next_seq_ - first_seq));
    counters_.duplicates += skip;
  }
  for (std::size_t i = begin + skip; i < end; ++i)
    step(batch.observation(i), batch.action(i), batch.behavior_prob[i], batch.reward(i), batch.behavior_policy[i]);
  counters_.transitions_seen += n - skip;
  next_seq_ = std::max<std::uint64_t>(next_seq_, first_seq + n);
}

void Learner::step(const double* obs, const double* action, double behavior_prob, const double* rewards,
                   std::int32_t behavior_policy) {
  if (options_.sigma_lift_at > 0.0 && stream_steps() == options_.sigma_lift_at)
    policy_.widen_params(theta_.data(), BehaviorSpread{1.0, options_.sigma_lift_to});  // --sigma-lift-at
  if (options_.mode == LearnerMode::kOnPolicy) {
    if (behavior_policy != static_cast<std::int32_t>(task_)) {
      own_stream_broken_ = true;
      close_waiting(obs);  // obs is the successor of our last step; closed before counting this one (α_t's t)
      ++counters_.steps_skipped_other;
      return;
    }
    if (own_stream_broken_) {
      reset_trace();
      own_stream_broken_ = false;
    }
  }
  train(obs, action, behavior_prob, rewards[task_], behavior_policy != static_cast<std::int32_t>(task_));
}

namespace {
// Scales outside this range are folded into their vectors (a rare dense pass), so that the
// scaled vectors never underflow or overflow.
constexpr double kMinScale = 1e-150;
constexpr double kMaxScale = 1e150;
}  // namespace

void Learner::train(const double* obs, const double* action, double behavior_prob, double reward,
                    bool other_policy) {
  sync_params_at(obs);
  // π'_t arrives as a probability (density), so π is wanted as one too, not as its logarithm.
  const double p = tabular_ != nullptr ? tabular_->prob_and_eligibility(theta_.data(), obs, action, eligibility_)
                                       : policy_.prob_and_eligibility(theta_.data(), obs, action, eligibility_);
  double rho = p / behavior_prob;
  if (options_.truncate > 0.0 && rho > options_.truncate) rho = options_.truncate;
  if (critic_ || action_critic_) {
    if (!std::isfinite(rho)) {
      ++counters_.nonfinite_updates;
      reset_trace();
      return;
    }
    if (action_critic_) {
      train_expected(obs, action, rho, reward, other_policy ? other_step_factor() : 1.0);
      count_trained(rho, reward);
      return;
    }
    if (other_policy && options_.other_policy_scale != 1.0)
      for (std::size_t j = 0; j < eligibility_.count; ++j) eligibility_.value[j] *= options_.other_policy_scale;
    train_critic(obs, rho, reward, other_policy ? other_step_factor() : 1.0);
    count_trained(rho, reward);
    return;
  }
  const double gamma = options_.gamma;
  const double likelihood = (1.0 + gamma * likelihood_ratio_) * rho;
  if (!std::isfinite(rho) || !std::isfinite(likelihood)) {
    ++counters_.nonfinite_updates;
    reset_trace();
    return;
  }
  likelihood_ratio_ = likelihood;
  const double decay = gamma * rho;
  const double advantage = reward - baseline_;
  const double next_trace_scale = trace_scale_ * decay;
  const double next_update_scale = update_scale_ * gamma;

  if (advantage == 0.0 && next_trace_scale >= kMinScale && next_trace_scale <= kMaxScale &&
      next_update_scale >= kMinScale) {
    // Sparse step. ē ← L e + γρ ē: scale, then add L e / scale at e's non-zeros.
    trace_scale_ = next_trace_scale;
    const double added = likelihood / next_trace_scale;
    double* __restrict trace = trace_.data();
    const std::uint32_t* __restrict index = eligibility_.index.data();
    const double* __restrict value = eligibility_.value.data();
    const std::size_t count = eligibility_.count;
    for (std::size_t j = 0; j < count; ++j) trace[index[j]] += added * value[j];
    // Δθ̄ ← γ Δθ̄: only its scale changes, so its direction, and θ's step, stay the same.
    update_scale_ = next_update_scale;
    double increment = options_.alpha * update_scale_;  // plain: θ += α Δθ̄
    if (options_.step == StepRule::kNormalized) increment = update_norm_ > 0.0 ? options_.alpha / update_norm_ : 0.0;
    if (!std::isfinite(increment)) increment = 0.0;  // as in train_dense: no step along a vanished Δθ̄
    if (!std::isfinite(pending_steps_ + increment)) materialize_theta();
    pending_steps_ += increment;
  } else {
    train_dense(likelihood, decay, advantage);
  }

  if (options_.baseline == BaselineKind::kAverage) baseline_ += options_.baseline_rate * (reward - baseline_);
  count_trained(rho, reward);
}

void Learner::count_trained(double rho, double reward) {
  ++counters_.steps_trained;
  last_rho_ = rho;
  ++window_.steps;
  window_.sum_rho += rho;
  window_.sum_rho_sq += rho * rho;
  window_.max_rho = std::max(window_.max_rho, rho);
  window_.sum_reward += reward;
}

void Learner::train_dense(double likelihood, double decay, double advantage) {
  materialize_theta();
  const double gamma = options_.gamma;
  const std::size_t n = theta_.size();
  double* __restrict trace = trace_.data();
  double* __restrict update = update_.data();
  // The scales are folded in here: afterwards both are 1 again.
  const double trace_factor = decay * trace_scale_;
  const double update_factor = gamma * update_scale_;
  trace_scale_ = 1.0;
  update_scale_ = 1.0;

  // Pass 1: ē ← γρ ē and Δθ̄ ← (r − b) ē + γ Δθ̄, accumulating |Δθ̄|₁ (the simd reduction lets
  // the compiler keep partial sums in vector lanes) ...
  double norm = 0.0;
#pragma omp simd reduction(+ : norm)
  for (std::size_t k = 0; k < n; ++k) {
    const double e = trace_factor * trace[k];
    trace[k] = e;
    const double d = advantage * e + update_factor * update[k];
    update[k] = d;
    norm += std::fabs(d);
  }
  // ... then the sparse L·e part of ē at the eligibility's non-zeros, fixing the norm there.
  for (std::size_t j = 0; j < eligibility_.count; ++j) {
    const std::uint32_t i = eligibility_.index[j];
    const double added = likelihood * eligibility_.value[j];
    trace[i] += added;
    const double before = update[i];
    const double after = before + advantage * added;
    update[i] = after;
    norm += std::fabs(after) - std::fabs(before);
  }
  if (!std::isfinite(norm)) {
    // Overflowed ratios poisoned the trace: never let it reach θ.
    ++counters_.nonfinite_updates;
    clear_averaged_update();
    reset_trace();
    return;
  }
  update_norm_ = std::max(norm, 0.0);

  // Pass 2: the step.
  double scale = options_.alpha;
  // A subnormal |Δθ̄|₁ (e.g. an average baseline decayed toward 0) makes α / |Δθ̄|₁ overflow: no step then.
  if (options_.step == StepRule::kNormalized)
    scale = update_norm_ > 0.0 && std::isfinite(options_.alpha / update_norm_) ? options_.alpha / update_norm_ : 0.0;
  if (scale != 0.0) {
    double* __restrict theta = theta_.data();
#pragma omp simd
    for (std::size_t i = 0; i < n; ++i) theta[i] += scale * update[i];
  }
}

}  // namespace chorus

namespace chorus {

void Learner::train_critic(const double* obs, double rho, double reward, double step_scale) {
  policy_.value_features(obs, features_);
  close_pending();  // the waiting step's successor is this step's state
  std::swap(pending_.eligibility, eligibility_);
  std::swap(pending_.features, features_);
  pending_.rho = rho;
  pending_.reward = reward;
  pending_.step_scale = step_scale;
  pending_.active = true;
}

void Learner::close_pending() {
  if (!pending_.active) return;
  pending_.active = false;
  const double delta = critic_->td_error(pending_.features, pending_.reward, features_);
  if (!std::isfinite(delta)) {
    ++counters_.nonfinite_updates;
    reset_trace();
    return;
  }
  critic_->update(pending_.features, pending_.rho, delta);
  const SparseGradient& e = pending_.eligibility;
  const double rho = pending_.rho;
  const double step = actor_step_size() * pending_.step_scale * delta;
  double* __restrict theta = theta_.data();
  if (!actor_rms_.empty()) {
    rms_step(delta);
    return;
  }
  const double sigma_step = step * options_.sigma_alpha_scale;
  if (actor_trace_.empty()) {  // λ_θ = 0: z_θ = ρ̄ e, at e's non-zeros only
    for (std::size_t j = 0; j < e.count; ++j)
      theta[e.index[j]] += (e.index[j] < sigma_begin_ ? step : sigma_step) * rho * e.value[j];
    return;
  }
  trace_step(actor_trace_, theta, rho * options_.actor_lambda, rho, e, step);  // z_θ and θ += αδ z_θ
  if (options_.sigma_alpha_scale != 1.0) scale_sigma_step(step);
}

void Learner::scale_sigma_step(double step) {
  const double extra = (options_.sigma_alpha_scale - 1.0) * step;
  for (std::size_t i = sigma_begin_; i < theta_.size(); ++i) theta_[i] += extra * actor_trace_[i];
}

double Learner::stream_steps() const {
  return static_cast<double>(counters_.steps_trained + counters_.steps_skipped_other);
}

double Learner::actor_step_size() const {
  if (options_.alpha_decay <= 0.0) return options_.alpha;
  return options_.alpha / (1.0 + stream_steps() / options_.alpha_decay);
}

double Learner::other_step_factor() const {
  return stream_steps() >= options_.other_step_from ? options_.other_step_scale : 1.0;
}

void Learner::rms_step(double delta) {
  const SparseGradient& e = pending_.eligibility;
  const double rho = pending_.rho;
  const double decay = options_.actor_rms;
  const double eps = options_.actor_rms_eps;
  const double alpha = actor_step_size() * pending_.step_scale;
  const double sigma_eps = options_.sigma_rms_eps > 0.0 ? options_.sigma_rms_eps : eps;
  const double sigma_alpha = alpha * options_.sigma_alpha_scale;
  // v_i ← keep · v_i + add · g²: plain keep = d, add = 1 − d; weighted keep = 1 − (1 − d) ρ̄, written
  // d + (1 − d)(1 − ρ̄) so that ρ̄ = 1 (the on-policy learner's own steps) is plain bit for bit.
  const bool weighted = options_.actor_rms_moment == RmsMoment::kWeighted;
  const double keep = weighted ? decay + (1.0 - decay) * (1.0 - rho) : decay;
  const double add = weighted ? (1.0 - decay) / rho : 1.0 - decay;  // g ≠ 0 implies ρ̄ > 0
  double* __restrict theta = theta_.data();
  double* __restrict v = actor_rms_.data();
  const auto apply = [&](std::size_t i, double g) {
    if (g == 0.0) return;
    v[i] = keep * v[i] + add * g * g;
    if (i < sigma_begin_)
      theta[i] += alpha * g / (std::sqrt(v[i]) + eps);
    else
      theta[i] += sigma_alpha * g / (std::sqrt(v[i]) + sigma_eps);
  };
  if (actor_trace_.empty()) {  // λ_θ = 0: z_θ = ρ̄ e
    for (std::size_t j = 0; j < e.count; ++j) apply(e.index[j], delta * rho * e.value[j]);
    return;
  }
  double* __restrict z = actor_trace_.data();
  const std::size_t n = actor_trace_.size();
  const double trace_decay = rho * options_.actor_lambda;
  for (std::size_t i = 0; i < n; ++i) z[i] *= trace_decay;
  for (std::size_t j = 0; j < e.count; ++j) z[e.index[j]] += rho * e.value[j];
  for (std::size_t i = 0; i < n; ++i) apply(i, delta * z[i]);
}

}  // namespace chorus

namespace chorus {

void Learner::close_waiting(const double* next_obs) {
  if (!pending_.active) return;
  policy_.value_features(next_obs, features_);
  if (action_critic_)
    close_expected(next_obs);
  else
    close_pending();
}

void Learner::train_expected(const double* obs, const double* action, double rho, double reward,
                             double step_scale) {
  policy_.value_features(obs, features_);
  if (pending_.active) close_expected(obs);  // the waiting step's successor is this step's state
  if (step_scale > 0.0) expected_actor_step(obs, step_scale);
  std::swap(pending_.features, features_);
  policy_.action_features(action, pending_.action_features.data());
  pending_.rho = rho;
  pending_.reward = reward;
  pending_.active = true;
}

void Learner::close_expected(const double* next_obs) {
  pending_.active = false;
  const std::size_t m = coeffs_.size();
  action_critic_->coefficients(features_, coeffs_.data());  // c(s′)
  policy_.expected_action_features(theta_.data(), next_obs, expected_features_.data());
  double next_value = 0.0;
  for (std::size_t n = 0; n < m; ++n) next_value += coeffs_[n] * expected_features_[n];
  action_critic_->coefficients(pending_.features, coeffs_.data());  // c(s)
  double value = 0.0;
  for (std::size_t n = 0; n < m; ++n) value += coeffs_[n] * pending_.action_features[n];
  const double delta = pending_.reward - action_critic_->reward_rate() + next_value - value;
  if (!std::isfinite(delta)) {
    ++counters_.nonfinite_updates;
    reset_trace();
    return;
  }
  action_critic_->update(pending_.features, pending_.action_features.data(), pending_.rho, delta);
}

void Learner::expected_actor_step(const double* obs, double step_scale) {
  action_critic_->coefficients(features_, coeffs_.data());
  policy_.expected_gradient(theta_.data(), obs, coeffs_.data(), gradient_);
  const double alpha = actor_step_size() * step_scale;
  const double sigma_alpha = alpha * options_.sigma_alpha_scale;
  for (std::size_t j = 0; j < gradient_.count; ++j)
    if (!std::isfinite(gradient_.value[j])) {  // refused whole, before any entry moves
      ++counters_.nonfinite_updates;
      return;
    }
  double* __restrict theta = theta_.data();
  for (std::size_t j = 0; j < gradient_.count; ++j) {
    const std::size_t i = gradient_.index[j];
    const double g = gradient_.value[j];
    double step = g;
    if (!actor_rms_.empty()) {
      if (g == 0.0) continue;
      double& v = actor_rms_[i];
      v = options_.actor_rms * v + (1.0 - options_.actor_rms) * g * g;
      const double eps = i >= sigma_begin_ && options_.sigma_rms_eps > 0.0 ? options_.sigma_rms_eps : options_.actor_rms_eps;
      step = g / (std::sqrt(v) + eps);
    }
    theta[i] += (i < sigma_begin_ ? alpha : sigma_alpha) * step;
  }
}

}  // namespace chorus
