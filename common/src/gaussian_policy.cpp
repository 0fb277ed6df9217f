#include "chorus/gaussian_policy.hpp"

#include <algorithm>
#include <cmath>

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

void GaussianPolicy::moments_at(const double* theta, const double* obs, ActiveFeatures& active, Moments& out) const {
  features_.compute(obs, active);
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
  Moments m;
  moments_at(theta, obs, active, m);
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i) {
    mean[i] = m[i].mean;
    sigma[i] = m[i].sigma;
  }
}

double GaussianPolicy::sample(const double* theta, const double* obs, Rng& rng, double* action) const {
  ActiveFeatures active;
  Moments m;
  moments_at(theta, obs, active, m);
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i) action[i] = m[i].mean + m[i].sigma * rng.normal();
  return log_density(m, action);
}

double GaussianPolicy::log_prob(const double* theta, const double* obs, const double* action) const {
  ActiveFeatures active;
  Moments m;
  moments_at(theta, obs, active, m);
  return log_density(m, action);
}

double GaussianPolicy::log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                                SparseGradient& eligibility) const {
  ActiveFeatures active;
  Moments m;
  moments_at(theta, obs, active, m);
  double by_mean[kCrawlerActionDim], by_sigma[kCrawlerActionDim];
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i) {
    by_mean[i] = m[i].mean_eligibility(action[i]);  // times x_k
    by_sigma[i] = m[i].sigma_eligibility(action[i]);
  }
  push_gradient(active, by_mean, by_sigma, eligibility);
  return log_density(m, action);
}

void GaussianPolicy::push_gradient(const ActiveFeatures& active, const double* by_mean, const double* by_sigma,
                                   SparseGradient& out) const {
  out.count = 0;
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i)
    for (std::size_t n = 0; n < active.count; ++n)
      out.push(static_cast<std::uint32_t>(mean_param(i, active.index[n])), by_mean[i] * active.value[n]);
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i) out.push(static_cast<std::uint32_t>(sigma_param(i)), by_sigma[i]);
}

namespace {
constexpr std::size_t kCenters = GaussianPolicy::kRbfCenters;
constexpr double kWidth = 1.0 / static_cast<double>(kCenters);
double center(std::size_t k) { return (static_cast<double>(k) + 0.5) * kWidth; }
/// E_{x∼N(μ,σ²)} exp(−(x − c)² / (2w²)) = (w / √S) exp(−(μ − c)² / (2S)), S = w² + σ², per centre;
/// with its slopes in μ and σ.
void smoothed_bumps(double mu, double sigma, double* g, double* dg_dmu, double* dg_dsigma) {
  const double s = kWidth * kWidth + sigma * sigma;
  const double scale = kWidth / std::sqrt(s);
  for (std::size_t k = 0; k < kCenters; ++k) {
    const double u = mu - center(k);
    g[k] = scale * std::exp(-u * u / (2.0 * s));
    if (dg_dmu) dg_dmu[k] = -g[k] * u / s;
    if (dg_dsigma) dg_dsigma[k] = g[k] * sigma / s * (u * u / s - 1.0);
  }
}
/// ψ = (1, g1[k] g2[l] for k, l in 0..7): the constant, then the products row by row.
void write_bump_products(const double* g1, const double* g2, double* out) {
  out[0] = 1.0;
  for (std::size_t k = 0; k < kCenters; ++k)
    for (std::size_t l = 0; l < kCenters; ++l) out[1 + k * kCenters + l] = g1[k] * g2[l];
}
}  // namespace

void GaussianPolicy::action_features(const double* action, double* out) const {
  double g1[kCenters], g2[kCenters];
  for (std::size_t k = 0; k < kCenters; ++k) {
    const double u1 = action[0] - center(k), u2 = action[1] - center(k);
    g1[k] = std::exp(-u1 * u1 / (2.0 * kWidth * kWidth));
    g2[k] = std::exp(-u2 * u2 / (2.0 * kWidth * kWidth));
  }
  write_bump_products(g1, g2, out);
}

void GaussianPolicy::expected_action_features(const double* theta, const double* obs, double* out) const {
  ActiveFeatures active;
  Moments m;
  moments_at(theta, obs, active, m);
  double g1[kCenters], g2[kCenters];
  smoothed_bumps(m[0].mean, m[0].sigma, g1, nullptr, nullptr);
  smoothed_bumps(m[1].mean, m[1].sigma, g2, nullptr, nullptr);
  write_bump_products(g1, g2, out);
}

void GaussianPolicy::expected_gradient(const double* theta, const double* obs, const double* c,
                                       SparseGradient& gradient) const {
  ActiveFeatures active;
  Moments m;
  moments_at(theta, obs, active, m);
  double g1[kCenters], d1m[kCenters], d1s[kCenters], g2[kCenters], d2m[kCenters], d2s[kCenters];
  smoothed_bumps(m[0].mean, m[0].sigma, g1, d1m, d1s);
  smoothed_bumps(m[1].mean, m[1].sigma, g2, d2m, d2s);
  double by_mean[2] = {0.0, 0.0}, by_sigma[2] = {0.0, 0.0};
  for (std::size_t k = 0; k < kCenters; ++k)
    for (std::size_t l = 0; l < kCenters; ++l) {
      const double ckl = c[1 + k * kCenters + l];
      by_mean[0] += ckl * d1m[k] * g2[l];
      by_sigma[0] += ckl * d1s[k] * g2[l];
      by_mean[1] += ckl * g1[k] * d2m[l];
      by_sigma[1] += ckl * g1[k] * d2s[l];
    }
  for (std::size_t i = 0; i < kCrawlerActionDim; ++i) {  // through dμ/d(activation) and dσ/dθ_σ = σ d ln σ/dθ_σ
    by_mean[i] *= m[i].mean_slope;
    by_sigma[i] = by_sigma[i] * m[i].sigma * m[i].sigma_slope;
  }
  push_gradient(active, by_mean, by_sigma, gradient);
}

}  // namespace chorus
