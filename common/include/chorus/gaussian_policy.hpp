#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "chorus/bounded_gaussian.hpp"
#include "chorus/policy.hpp"

namespace chorus {

/// Crawler observation layout: (φ1, φ2, φ3) = joint 1 and joint 2 angles normalized to
/// [0, 1], touch sensor 0/1.
constexpr std::size_t kCrawlerObservationDim = 3;
/// Crawler action layout: commanded joint 1 and joint 2 angles, normalized to [0, 1].
constexpr std::size_t kCrawlerActionDim = 2;

/// How the crawler observation becomes the feature vector X of the policy (paper §4.2).
enum class FeatureKind {
  kBroad,  ///< X = (φ1, φ2, φ3, 1−φ1, 1−φ2, 1−φ3): broad state generalization, 6 features
  kGrid,   ///< one-hot box of an 8 (φ1) x 8 (φ2) x 2 (φ3) grid: 128 features, one active
};

/// Parses "broad" or "grid"; throws InputError otherwise.
FeatureKind parse_feature_kind(const std::string& text);
/// Inverse of parse_feature_kind.
const char* to_string(FeatureKind kind);

/// The non-zero entries of one feature vector (at most FeatureMap::kMaxActive).
struct ActiveFeatures {
  std::array<std::uint32_t, 6> index{};
  std::array<double, 6> value{};
  std::size_t count = 0;
};

/// A feature map of the crawler observation.
class FeatureMap {
 public:
  /// Bins per joint angle of the grid map.
  static constexpr std::size_t kGridBins = 8;
  /// Upper bound on the active (non-zero) features of any map.
  static constexpr std::size_t kMaxActive = 6;

  /// The map of kind `kind`.
  explicit FeatureMap(FeatureKind kind) : kind_(kind) {}
  /// Feature kind.
  FeatureKind kind() const { return kind_; }
  /// Length of X: 6 (broad) or 8*8*2 = 128 (grid).
  std::size_t dim() const { return kind_ == FeatureKind::kBroad ? 6 : kGridBins * kGridBins * 2; }
  /// Most non-zero features one observation can have: 6 (broad) or 1 (grid).
  std::size_t max_active() const { return kind_ == FeatureKind::kBroad ? 6 : 1; }
  /// Writes the non-zero features of `obs` (kCrawlerObservationDim doubles) into `out`.
  /// Grid box of φ: min(7, floor(8 φ)) per joint, touch = φ3 >= 0.5; box index
  /// (b1 * 8 + b2) * 2 + touch.
  void compute(const double* obs, ActiveFeatures& out) const;

 private:
  FeatureKind kind_;
};

/// Gaussian policy of the crawler (paper §4.2), per action dimension i in {0, 1}:
///   a_i ~ N(μ_i, σ_i²),  μ_i = sigmoid(Σ_k x_k θ_ik),  σ_i = sigmoid(θ_σi).
/// θ layout (num_params = 2 K + 2 for K features): θ[i * K + k] = θ_ik (mean weights of
/// action dimension i), then θ[2 K + i] = θ_σi (the state-independent spread of dimension i).
/// At θ = 0 every action dimension is N(0.5, 0.5²).
/// The sample is returned unclipped (the environment clips the command), and every density
/// is that of the unclipped sample, computed in log space; each dimension is a BoundedGaussian
/// on [0, 1] (chorus/bounded_gaussian.hpp: the σ floor kMinSigmaParam, σ_i >= 2.1e-9).
/// Eligibility non-zeros: the mean weights of the active features of both dimensions, then
/// both σ parameters (2 * active + 2: 14 broad, 4 grid).
class GaussianPolicy final : public Policy {
 public:
  /// A Gaussian policy over the features of `kind`.
  explicit GaussianPolicy(FeatureKind kind);
  std::size_t num_params() const override { return 2 * features_.dim() + kCrawlerActionDim; }
  std::size_t max_eligibility_nonzeros() const override { return 2 * features_.max_active() + kCrawlerActionDim; }
  double sample(const double* theta, const double* obs, Rng& rng, double* action) const override;
  double log_prob(const double* theta, const double* obs, const double* action) const override;
  double log_prob_and_eligibility(const double* theta, const double* obs, const double* action,
                                  SparseGradient& eligibility) const override;

  /// Critic features: the policy's own feature map X (6 broad, 128 grid).
  std::size_t num_value_features() const override { return features_.dim(); }
  std::size_t max_value_features() const override { return features_.max_active(); }
  void value_features(const double* obs, SparseGradient& features) const override;
  /// The two σ parameters θ_σi (at 2 K) are read for every observation.
  std::size_t state_independent_begin() const override { return sigma_param(0); }
  /// σ_i → max(factor · σ_i, floor), within the sigmoid's cap, on every dimension (widened_sigma_param).
  void widen_params(double* theta, const BehaviorSpread& spread) const override {
    for (std::size_t i = 0; i < kCrawlerActionDim; ++i)
      theta[sigma_param(i)] = widened_sigma_param(theta[sigma_param(i)], spread.factor, spread.floor);
  }

  /// Centres per action dimension of the RBF action features.
  static constexpr std::size_t kRbfCenters = 8;
  /// Action features: a constant, then Gaussian bumps on an 8 x 8 grid of the commanded angles,
  /// ψ_{1 + 8k + l}(a) = g_k(a_1) g_l(a_2), g_k(x) = exp(−(x − c_k)² / (2w²)), centres
  /// c_k = (k + 1/2) / 8, width w = 1/8 (the unclipped sample), so Q(s, ·) is smooth in the
  /// action and E_π[ψ] and its gradient are exact in closed form.
  std::size_t num_action_features() const override { return 1 + kRbfCenters * kRbfCenters; }
  void action_features(const double* action, double* out) const override;
  /// E_π[ψ_{1 + 8k + l}] = G_k(μ_1, σ_1) G_l(μ_2, σ_2), G_k(μ, σ) = (w / √S) exp(−(μ − c_k)² / (2S)),
  /// S = w² + σ²: a bump smoothed by the policy's Gaussian.
  void expected_action_features(const double* theta, const double* obs, double* out) const override;
  /// ∂/∂θ Σ_n c_n E_π[ψ_n] through G's slopes in μ and σ, carried to θ through μ's and σ's
  /// slopes (mean weights of the active features, then both σ parameters, as in the eligibility).
  void expected_gradient(const double* theta, const double* obs, const double* coeffs,
                         SparseGradient& gradient) const override;

  /// Writes μ (kCrawlerActionDim doubles) and σ of `obs` under `theta`.
  void mean_and_sigma(const double* theta, const double* obs, double* mean, double* sigma) const;
  /// The feature map.
  const FeatureMap& features() const { return features_; }
  /// Index of θ_ik in θ.
  std::size_t mean_param(std::size_t action_dim, std::size_t feature) const {
    return action_dim * features_.dim() + feature;
  }
  /// Index of θ_σi in θ.
  std::size_t sigma_param(std::size_t action_dim) const { return 2 * features_.dim() + action_dim; }

 private:
  /// Per action dimension: μ, σ and their slopes.
  using Moments = std::array<BoundedGaussian, kCrawlerActionDim>;
  /// The active features of `obs` into `active`, then their moments into `out`.
  void moments_at(const double* theta, const double* obs, ActiveFeatures& active, Moments& out) const;
  static double log_density(const Moments& m, const double* action);
  /// Writes a gradient in the eligibility's layout: by_mean[i] · x_k at θ_ik for the active
  /// features, then by_sigma[i] at θ_σi.
  void push_gradient(const ActiveFeatures& active, const double* by_mean, const double* by_sigma,
                     SparseGradient& out) const;

  FeatureMap features_;
};

}  // namespace chorus
