#pragma once
#include <cmath>

namespace chorus {

/// Floor applied to a Gaussian policy's spread parameter θ_σ when computing σ: σ is evaluated
/// at max(θ_σ, kMinSigmaParam), so σ >= width · sigmoid(−20) ≈ 2.1e-9 · width, every log
/// density and eligibility of a finite action is finite, and below the floor the σ gradient is 0.
constexpr double kMinSigmaParam = -20.0;

/// sigmoid(z) = 1 / (1 + e^−z) without overflow for any finite z.
inline double sigmoid(double z) {
  if (z >= 0) return 1.0 / (1.0 + std::exp(-z));
  const double e = std::exp(z);
  return e / (1.0 + e);
}

/// Ceiling of a widened spread parameter (widened_sigma_param): σ ≤ width · sigmoid(20), within
/// 2.1e-9 · width of the width, the sigmoid parameterization's own bound, mirrored from the floor.
constexpr double kMaxWidenedSigmaParam = 20.0;

/// ln sigmoid(z) without overflow or cancellation.
inline double log_sigmoid(double z) {
  if (z >= 0) return -std::log1p(std::exp(-z));
  return z - std::log1p(std::exp(z));
}

/// The spread parameter whose σ is `factor` (>= 1) times σ(sigma_param) (evaluated at the floor
/// as BoundedGaussian::at does), raised to at least `floor` (a share of the width, [0, 0.5]),
/// capped at σ(kMaxWidenedSigmaParam) and never below σ(sigma_param):
/// θ'_σ = logit(min(max(factor · sigmoid(max(θ_σ, kMinSigmaParam)), floor), sigmoid(kMaxWidenedSigmaParam))).
/// The width multiplies both sides, so one function serves every BoundedGaussian. Factor 1
/// returns `sigma_param` itself, bit for bit, wherever its σ is at or above the floor.
inline double widened_sigma_param(double sigma_param, double factor, double floor = 0.0) {
  const double spread = sigma_param > kMinSigmaParam ? sigma_param : kMinSigmaParam;
  const double own = sigmoid(spread);
  if (factor == 1.0 && own >= floor) return sigma_param;
  const double widened = factor * own;
  const double s = widened > floor ? widened : floor;
  if (s >= sigmoid(kMaxWidenedSigmaParam)) return sigma_param > kMaxWidenedSigmaParam ? sigma_param : kMaxWidenedSigmaParam;
  return std::log(s) - std::log1p(-s);
}

/// One action dimension of a Gaussian policy whose mean and spread stay inside [low, low + width]:
///   a ~ N(μ, σ²),  μ = low + width · sigmoid(activation),  σ = width · sigmoid(max(θ_σ, kMinSigmaParam)).
/// The crawler's policy is the case low = 0, width = 1 (bit for bit). Densities are those of
/// the unclipped sample, in log space.
struct BoundedGaussian {
  double mean = 0.0;         ///< μ
  double mean_slope = 0.0;   ///< dμ / d(activation) = width · s (1 − s), s = sigmoid(activation)
  double sigma = 0.0;        ///< σ
  double log_sigma = 0.0;    ///< ln σ
  double sigma_slope = 0.0;  ///< d ln σ / dθ_σ = 1 − sigmoid(θ_σ), or 0 below the floor

  /// The moments of a dimension with bounds (low, width) at `activation` and spread parameter `sigma_param`.
  static BoundedGaussian at(double low, double width, double activation, double sigma_param) {
    BoundedGaussian g;
    const double s = sigmoid(activation);
    g.mean = low + width * s;
    g.mean_slope = width * (s * sigmoid(-activation));
    const double spread = sigma_param > kMinSigmaParam ? sigma_param : kMinSigmaParam;
    g.sigma = width * sigmoid(spread);
    g.log_sigma = std::log(width) + log_sigmoid(spread);
    g.sigma_slope = sigma_param > kMinSigmaParam ? sigmoid(-spread) : 0.0;
    return g;
  }
  /// ln N(a; μ, σ²).
  double log_density(double a) const {
    constexpr double kHalfLogTwoPi = 0.91893853320467274178;  // ln(2π) / 2
    const double z = (a - mean) / sigma;
    return -0.5 * z * z - log_sigma - kHalfLogTwoPi;
  }
  /// ∂ ln N(a; μ, σ²) / ∂(activation) = (a − μ) / σ² · dμ/d(activation).
  double mean_eligibility(double a) const { return ((a - mean) / sigma / sigma) * mean_slope; }
  /// ∂ ln N(a; μ, σ²) / ∂θ_σ = ((a − μ)² / σ² − 1) · d ln σ / dθ_σ.
  double sigma_eligibility(double a) const {
    const double z = (a - mean) / sigma;
    return (z * z - 1.0) * sigma_slope;
  }
};

}  // namespace chorus
