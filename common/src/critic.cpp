#include "chorus/critic.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "chorus/config_fields.hpp"
#include "chorus/demand.hpp"
#include "chorus/environment.hpp"

namespace chorus {

void DifferentialCritic::validate(const CriticOptions& options) {
  check_range("--critic-step", options.step, 0.0, 1.0, RangeEnds::kOpenLow);
  check_range("--rate-ratio", options.rate_ratio, 0.0, 1.0, RangeEnds::kOpenLow);
  check_range("--critic-lambda", options.lambda, 0.0, 1.0);
}

void trace_step(std::vector<double>& z, double* target, double decay, double weight, const SparseGradient& g,
                double scale) {
  double* __restrict trace = z.data();
  double* __restrict out = target;
  const std::size_t n = z.size();
  for (std::size_t i = 0; i < n; ++i) {
    trace[i] *= decay;
    out[i] += scale * trace[i];
  }
  for (std::size_t j = 0; j < g.count; ++j) {
    const double added = weight * g.value[j];
    trace[g.index[j]] += added;
    out[g.index[j]] += scale * added;
  }
}

DifferentialCritic::DifferentialCritic(std::size_t num_features, CriticOptions options) : options_(options) {
  validate(options_);
  state_.weights.assign(num_features, 0.0);
  state_.trace.assign(options_.lambda > 0.0 ? num_features : 0, 0.0);
}

double DifferentialCritic::value(const SparseGradient& x) const {
  double v = 0.0;
  for (std::size_t j = 0; j < x.count; ++j) v += state_.weights[x.index[j]] * x.value[j];
  return v;
}

double DifferentialCritic::td_error(const SparseGradient& x, double reward, const SparseGradient& x_next) const {
  return reward - state_.reward_rate + value(x_next) - value(x);
}

void DifferentialCritic::update(const SparseGradient& x, double rho, double delta) {
  const double beta = options_.step;
  state_.reward_rate += options_.rate_ratio * beta * rho * delta;
  if (options_.lambda == 0.0) {
    for (std::size_t j = 0; j < x.count; ++j) state_.weights[x.index[j]] += beta * delta * rho * x.value[j];
    return;
  }
  trace_step(state_.trace, state_.weights.data(), rho * options_.lambda, rho, x, beta * delta);
}

namespace {

/// Exchanges `state`'s trace with `other`, which must have its length.
void swap_trace_of(CriticState& state, std::vector<double>& other) {
  CHORUS_DEMAND(other.size() == state.trace.size(), "a swapped-in critic trace has the critic's length");
  state.trace.swap(other);
}

/// `into` = `from` when their weights and traces have equal lengths; otherwise throws InputError
/// naming `what` and both sizes.
void restore_sized(CriticState& into, const CriticState& from, const char* what) {
  if (from.weights.size() != into.weights.size() || from.trace.size() != into.trace.size())
    throw InputError(std::string(what) + " state has " + std::to_string(from.weights.size()) + " weights and " +
                     std::to_string(from.trace.size()) + " trace entries (expected " +
                     std::to_string(into.weights.size()) + " and " + std::to_string(into.trace.size()) + ")");
  into = from;
}

}  // namespace

void DifferentialCritic::reset_trace() { std::fill(state_.trace.begin(), state_.trace.end(), 0.0); }

void DifferentialCritic::swap_trace(std::vector<double>& other) { swap_trace_of(state_, other); }

void DifferentialCritic::restore(const CriticState& state) { restore_sized(state_, state, "critic"); }

ActionValueCritic::ActionValueCritic(std::size_t num_features, std::size_t num_action_features, CriticOptions options)
    : num_action_features_(num_action_features), options_(options) {
  DifferentialCritic::validate(options_);
  state_.weights.assign(num_features * num_action_features, 0.0);
  state_.trace.assign(options_.lambda > 0.0 ? state_.weights.size() : 0, 0.0);
}

void ActionValueCritic::coefficients(const SparseGradient& x, double* coeffs) const {
  const std::size_t m = num_action_features_;
  for (std::size_t n = 0; n < m; ++n) coeffs[n] = 0.0;
  for (std::size_t j = 0; j < x.count; ++j) {
    const double* row = state_.weights.data() + static_cast<std::size_t>(x.index[j]) * m;
    for (std::size_t n = 0; n < m; ++n) coeffs[n] += x.value[j] * row[n];
  }
}

void ActionValueCritic::update(const SparseGradient& x, const double* psi, double rho, double delta) {
  const double beta = options_.step;
  const std::size_t m = num_action_features_;
  state_.reward_rate += options_.rate_ratio * beta * delta;
  if (options_.lambda > 0.0) {
    double* __restrict z = state_.trace.data();
    double* __restrict w = state_.weights.data();
    const double decay = options_.lambda * std::min(rho, 1.0);
    const std::size_t n_all = state_.trace.size();
    for (std::size_t i = 0; i < n_all; ++i) z[i] *= decay;
    for (std::size_t j = 0; j < x.count; ++j)
      for (std::size_t n = 0; n < m; ++n) z[static_cast<std::size_t>(x.index[j]) * m + n] += x.value[j] * psi[n];
    for (std::size_t i = 0; i < n_all; ++i) w[i] += beta * delta * z[i];
    return;
  }
  for (std::size_t j = 0; j < x.count; ++j) {
    double* row = state_.weights.data() + static_cast<std::size_t>(x.index[j]) * m;
    const double step = beta * delta * x.value[j];
    for (std::size_t n = 0; n < m; ++n) row[n] += step * psi[n];
  }
}

void ActionValueCritic::reset_trace() { std::fill(state_.trace.begin(), state_.trace.end(), 0.0); }

void ActionValueCritic::swap_trace(std::vector<double>& other) { swap_trace_of(state_, other); }

void ActionValueCritic::restore(const CriticState& state) { restore_sized(state_, state, "action-value critic"); }

}  // namespace chorus
