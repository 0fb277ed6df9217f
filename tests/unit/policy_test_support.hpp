#pragma once
#include <catch2/catch.hpp>
#include <cstdint>
#include <vector>

#include "chorus/policy.hpp"
#include "chorus/random.hpp"

namespace chorus::test {

/// θ with independent N(0, scale²) entries.
inline std::vector<double> random_theta(std::size_t n, std::uint64_t seed, double scale) {
  Rng rng(seed);
  std::vector<double> theta(n);
  for (double& t : theta) t = scale * rng.normal();
  return theta;
}

/// The eligibility as a dense vector (summing repeated indices, if any).
inline std::vector<double> dense(const SparseGradient& g, std::size_t n) {
  std::vector<double> out(n, 0.0);
  for (std::size_t i = 0; i < g.count; ++i) {
    REQUIRE(g.index[i] < n);
    out[g.index[i]] += g.value[i];
  }
  return out;
}

}  // namespace chorus::test
