#include "chorus/gaussian_policy.hpp"

#include <algorithm>

#include "chorus/environment.hpp"

namespace chorus {

FeatureKind parse_feature_kind(const std::string& text) {
  if (text == "broad") return FeatureKind::kBroad;
  if (text == "grid") return FeatureKind::kGrid;
  throw InputError("unknown crawler features '" + text + "' (expected broad or grid)");
}

const char* to_string(FeatureKind kind) { return kind == FeatureKind::kBroad ? "broad" : "grid"; }

void FeatureMap::compute(const double* obs, ActiveFeatures& out) const {
  out.count = 0;
  if (kind_ == FeatureKind::kBroad) {
    for (std::uint32_t k = 0; k < kCrawlerObservationDim; ++k) {
      const double direct = obs[k];
      const double complement = 1.0 - obs[k];
      if (direct != 0.0) {
        out.index[out.count] = k;
        out.value[out.count++] = direct;
      }
      if (complement != 0.0) {
        out.index[out.count] = k + 3;
        out.value[out.count++] = complement;
      }
    }
    return;
  }
  const auto bin = [](double phi) {
    const double scaled = std::floor(phi * static_cast<double>(kGridBins));
    if (!(scaled > 0.0)) return std::size_t{0};  // also catches NaN
    return std::min(kGridBins - 1, static_cast<std::size_t>(scaled));
  };
  const std::size_t touch = obs[2] >= 0.5 ? 1 : 0;
  out.index[0] = static_cast<std::uint32_t>((bin(obs[0]) * kGridBins + bin(obs[1])) * 2 + touch);
  out.value[0] = 1.0;
  out.count = 1;
}

GaussianPolicy::GaussianPolicy(FeatureKind kind) : features_(kind) {}

void GaussianPolicy::moments(const double* theta, const ActiveFeatures& active, Moments& out) const {
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i) {
    double activation = 0.0;
    for (std::size_t n = 0; n < active.count; ++n) activation += active.value[n] * theta[mean_param(i, active.index[n])];
    out[i] = BoundedGaussian::at(0.0, 1.0, activation, theta[sigma_param(i)]);
  }
}

double GaussianPolicy::log_density(const Moments& m, const double* action) {
  double log_p = 0.0;
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i) log_p += m[i].log_density(action[i]);
  return log_p;
}

void GaussianPolicy::value_features(const double* obs, SparseGradient& features) const {
  ActiveFeatures active;
  features_.compute(obs, active);
  features.count = 0;
  for (std::size_t j = 0; j < active.count; ++j) features.push(active.index[j], active.value[j]);
}

void GaussianPolicy::mean_and_sigma(const double* theta, const double* obs, double* mean, double* sigma) const {
  ActiveFeatures active;
  features_.compute(obs, active);
  Moments m;
  moments(theta, active, m);
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i) {
    mean[i] = m[i].mean;
    sigma[i] = m[i].sigma;
  }
}

double GaussianPolicy::sample(const double* theta, const double* obs, Rng& rng, double* action) const {
  ActiveFeatures active;
  features_.compute(obs, active);
  Moments m;
  moments(theta, active, m);
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i) action[i] = m[i].mean + m[i].sigma * rng.normal();
  return log_density(m, action);
}

double GaussianPolicy::log_prob(const double* theta, const double* obs, const double* action) const {
  ActiveFeatures active;
  features_.compute(obs, active);
  Moments m;
  moments(theta, active, m);
  return log_density(m, action);
}

double GaussianPolicy::log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                                SparseGradient& eligibility) const {
  ActiveFeatures active;
  features_.compute(obs, active);
  Moments m;
  moments(theta, active, m);
  eligibility.count = 0;
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i) {
    const double per_feature = m[i].mean_eligibility(action[i]);  // times x_k
    for (std::size_t n = 0; n < active.count; ++n)
      eligibility.push(static_cast<std::uint32_t>(mean_param(i, active.index[n])), per_feature * active.value[n]);
  }
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i)
    eligibility.push(static_cast<std::uint32_t>(sigma_param(i)), m[i].sigma_eligibility(action[i]));
  return log_density(m, action);
}

}  // namespace chorus
