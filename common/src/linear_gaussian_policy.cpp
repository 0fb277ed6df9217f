#include "chorus/linear_gaussian_policy.hpp"

#include "chorus/linear_policy.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace chorus {
namespace {

std::string shown(const std::vector<double>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) text += (i == 0 ? "" : ", ") + std::to_string(values[i]);
  return text + "]";
}

}  // namespace

void ActionBox::clip(const double* action, double* clipped) const {
  for (std::size_t i = 0; i < low.size(); ++i) clipped[i] = std::min(std::max(action[i], low[i]), high[i]);
}

LinearGaussianPolicy::LinearGaussianPolicy(std::size_t observation_dim, std::size_t num_states, ActionBox box)
    : observation_dim_(observation_dim),
      num_states_(num_states),
      features_(num_states > 0 ? num_states : observation_dim + 1),
      box_(std::move(box)) {
  if (observation_dim == 0 || (num_states > 0 && observation_dim != 1))
    throw std::invalid_argument("linear-Gaussian policy: observation of " + std::to_string(observation_dim) +
                                " values with " + std::to_string(num_states) +
                                " states (expected a Box of D >= 1 values, or one state index)");
  const std::size_t m = box_.dim();
  if (m == 0 || m > kMaxActionDim || box_.high.size() != m)
    throw std::invalid_argument("linear-Gaussian policy: action bounds low " + shown(box_.low) + ", high " +
                                shown(box_.high) + " (expected 1 to " + std::to_string(kMaxActionDim) +
                                " values in each, as many in both)");
  for (std::size_t i = 0; i < m; ++i)
    if (!std::isfinite(box_.low[i]) || !std::isfinite(box_.high[i]) || !(box_.low[i] < box_.high[i]))
      throw std::invalid_argument("linear-Gaussian policy: action bounds of dimension " + std::to_string(i) +
                                  " are low " + std::to_string(box_.low[i]) + ", high " +
                                  std::to_string(box_.high[i]) + " (expected finite bounds with low < high)");
}

std::size_t LinearGaussianPolicy::state_of(const double* obs) const {
  const auto state = static_cast<std::size_t>(obs[0]);
  CHORUS_DEMAND(obs[0] >= 0.0 && state < num_states_, "state index outside the policy's states");
  return state;
}

double LinearGaussianPolicy::activation(const double* theta, const double* obs, std::size_t i) const {
  const double* row = theta + i * features_;
  return num_states_ > 0 ? row[state_of(obs)] : box_activation(row, obs, observation_dim_);
}

void LinearGaussianPolicy::moments(const double* theta, const double* obs, Moments& out) const {
  for (std::size_t i = 0; i < box_.dim(); ++i)
    out[i] = BoundedGaussian::at(box_.low[i], box_.high[i] - box_.low[i], activation(theta, obs, i),
                                 theta[sigma_param(i)]);
}

double LinearGaussianPolicy::log_density(const Moments& m, const double* action) const {
  double log_p = 0.0;
  for (std::size_t i = 0; i < box_.dim(); ++i) log_p += m[i].log_density(action[i]);
  return log_p;
}

void LinearGaussianPolicy::mean_and_sigma(const double* theta, const double* obs, double* mean, double* sigma) const {
  Moments m;
  moments(theta, obs, m);
  for (std::size_t i = 0; i < box_.dim(); ++i) {
    mean[i] = m[i].mean;
    sigma[i] = m[i].sigma;
  }
}

double LinearGaussianPolicy::sample(const double* theta, const double* obs, Rng& rng, double* action) const {
  Moments m;
  moments(theta, obs, m);
  for (std::size_t i = 0; i < box_.dim(); ++i) action[i] = m[i].mean + m[i].sigma * rng.normal();
  return log_density(m, action);
}

double LinearGaussianPolicy::log_prob(const double* theta, const double* obs, const double* action) const {
  Moments m;
  moments(theta, obs, m);
  return log_density(m, action);
}

double LinearGaussianPolicy::log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                                      SparseGradient& eligibility) const {
  Moments m;
  moments(theta, obs, m);
  eligibility.count = 0;
  for (std::size_t i = 0; i < box_.dim(); ++i) {
    // ∂ ln π / ∂θ_ik = ∂ ln N / ∂(θ_i · x) · x_k
    const double per_feature = m[i].mean_eligibility(action[i]);
    if (num_states_ > 0) {
      eligibility.push(static_cast<std::uint32_t>(mean_param(i, state_of(obs))), per_feature);
      continue;
    }
    for (std::size_t k = 0; k < observation_dim_; ++k)
      eligibility.push(static_cast<std::uint32_t>(mean_param(i, k)), per_feature * obs[k]);
    eligibility.push(static_cast<std::uint32_t>(mean_param(i, observation_dim_)), per_feature);
  }
  for (std::size_t i = 0; i < box_.dim(); ++i)
    eligibility.push(static_cast<std::uint32_t>(sigma_param(i)), m[i].sigma_eligibility(action[i]));
  return log_density(m, action);
}

void LinearGaussianPolicy::param_support(const double* obs, std::vector<std::uint32_t>& indices) const {
  if (num_states_ == 0) return Policy::param_support(obs, indices);
  const std::size_t state = state_of(obs);
  indices.clear();
  for (std::size_t i = 0; i < box_.dim(); ++i) indices.push_back(static_cast<std::uint32_t>(mean_param(i, state)));
  for (std::size_t i = 0; i < box_.dim(); ++i) indices.push_back(static_cast<std::uint32_t>(sigma_param(i)));
}

void LinearGaussianPolicy::value_features(const double* obs, SparseGradient& features) const {
  if (num_states_ == 0) return box_features(obs, observation_dim_, features);
  features.count = 0;
  features.push(static_cast<std::uint32_t>(state_of(obs)), 1.0);
}

}  // namespace chorus
