// Determinism and distribution checks of chorus::Rng (random.hpp).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "chorus/random.hpp"

using chorus::Rng;

namespace {

/// A mixed sequence of every kind of draw, as raw bits, so that equality is bit for bit.
std::vector<std::uint64_t> mixed_draws(std::uint64_t seed, int n) {
  Rng rng(seed);
  std::vector<std::uint64_t> out;
  out.reserve(static_cast<std::size_t>(3 * n));
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    const double z = rng.normal();
    std::uint64_t bits_u, bits_z;
    std::memcpy(&bits_u, &u, sizeof u);
    std::memcpy(&bits_z, &z, sizeof z);
    out.push_back(bits_u);
    out.push_back(bits_z);
    out.push_back(rng.uniform_int(1000003));
  }
  return out;
}

/// Sample mean and variance of n draws of `draw`.
template <class Draw>
void mean_var(int n, Draw draw, double& mean, double& var) {
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = draw();
    sum += x;
    sum_sq += x * x;
  }
  mean = sum / n;
  var = sum_sq / n - mean * mean;
}

}  // namespace

TEST_CASE("Rng: the same seed gives the same sequence bit for bit", "[random]") {
  const auto a = mixed_draws(12345, 5000);
  const auto b = mixed_draws(12345, 5000);
  CHECK(a == b);
  const auto c = mixed_draws(12346, 5000);
  CHECK(a != c);
}

TEST_CASE("Rng: the engine is the standard mt19937_64 (portable bits)", "[random]") {
  // The C++ standard fixes the 10000th output of a default-seeded (5489) mt19937_64:
  // 9981545732273789042. uniform() keeps the top 53 bits, so its 10000th value is fixed too.
  Rng rng(5489);
  double u = 0.0;
  for (int i = 0; i < 10000; ++i) u = rng.uniform();
  const double expected = static_cast<double>(9981545732273789042ULL >> 11) * 0x1.0p-53;
  CHECK(u == expected);
}

TEST_CASE("Rng: different streams and trials get different seeds and numbers", "[random]") {
  using chorus::Stream;
  using chorus::stream_seed;
  const std::uint64_t seed = 7;
  const Stream streams[] = {Stream::kEnvironment, Stream::kActor, Stream::kEvaluation, Stream::kLearner};
  std::vector<std::uint64_t> seeds;
  for (std::uint64_t trial = 0; trial < 3; ++trial)
    for (Stream s : streams) seeds.push_back(stream_seed(seed, trial, s));
  for (std::size_t i = 0; i < seeds.size(); ++i)
    for (std::size_t j = i + 1; j < seeds.size(); ++j) CHECK(seeds[i] != seeds[j]);
  // Deterministic function of its arguments.
  CHECK(stream_seed(seed, 1, Stream::kActor) == stream_seed(seed, 1, Stream::kActor));
  CHECK(stream_seed(seed, 0, Stream::kActor) != stream_seed(seed + 1, 0, Stream::kActor));

  // The first draws of two streams differ (not merely the seeds).
  Rng env(stream_seed(seed, 0, Stream::kEnvironment));
  Rng act(stream_seed(seed, 0, Stream::kActor));
  int equal = 0;
  for (int i = 0; i < 100; ++i) equal += env.uniform() == act.uniform();
  CHECK(equal == 0);
}

TEST_CASE("Rng::uniform lies in 0 <= u < 1 with the moments of U(0,1)", "[random]") {
  Rng rng(2024);
  const int n = 1000000;
  double lo = 1.0, hi = 0.0, sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    sum += u;
    sum_sq += u * u;
  }
  CHECK(lo >= 0.0);
  CHECK(hi < 1.0);
  const double mean = sum / n, var = sum_sq / n - mean * mean;
  // Var U = 1/12; Var (U - 1/2)^2 = 1/80 - 1/144 = 1/180. Tolerance: 5 standard errors.
  CHECK(std::abs(mean - 0.5) < 5.0 * std::sqrt(1.0 / 12.0 / n));
  CHECK(std::abs(var - 1.0 / 12.0) < 5.0 * std::sqrt(1.0 / 180.0 / n));
  // A tail mass check: P(U < 0.01) = 0.01.
  Rng rng2(99);
  int small = 0;
  for (int i = 0; i < n; ++i) small += rng2.uniform() < 0.01;
  CHECK(std::abs(small - 0.01 * n) < 5.0 * std::sqrt(n * 0.01 * 0.99));
}

TEST_CASE("Rng::normal has mean 0, variance 1 and normal tails", "[random]") {
  Rng rng(31337);
  const int n = 1000000;
  double mean = 0.0, var = 0.0;
  mean_var(n, [&] { return rng.normal(); }, mean, var);
  // SE of the mean 1/sqrt(n); of the variance sqrt(Var X^2 / n) = sqrt(2/n).
  CHECK(std::abs(mean) < 5.0 / std::sqrt(n));
  CHECK(std::abs(var - 1.0) < 5.0 * std::sqrt(2.0 / n));

  Rng rng2(4);
  int tail = 0;
  double fourth = 0.0;
  for (int i = 0; i < n; ++i) {
    const double z = rng2.normal();
    tail += std::abs(z) > 1.959963984540054;
    fourth += z * z * z * z;
  }
  CHECK(std::abs(tail - 0.05 * n) < 5.0 * std::sqrt(n * 0.05 * 0.95));
  // E Z^4 = 3, Var Z^4 = 105 - 9 = 96.
  CHECK(std::abs(fourth / n - 3.0) < 5.0 * std::sqrt(96.0 / n));
}

TEST_CASE("Rng::uniform_int is in range and unbiased", "[random]") {
  SECTION("small n: every value about equally often") {
    Rng rng(555);
    const std::uint64_t k = 6;
    const int n = 600000;
    std::vector<int> count(k, 0);
    for (int i = 0; i < n; ++i) {
      const std::uint64_t x = rng.uniform_int(k);
      REQUIRE(x < k);
      ++count[x];
    }
    const double p = 1.0 / k;
    for (std::uint64_t v = 0; v < k; ++v) CHECK(std::abs(count[v] - n * p) < 5.0 * std::sqrt(n * p * (1 - p)));
  }
  SECTION("n = 1 always gives 0") {
    Rng rng(1);
    for (int i = 0; i < 100; ++i) CHECK(rng.uniform_int(1) == 0);
  }
  SECTION("huge n: no modulo bias") {
    // n = 3 * 2^62. A plain `x % n` would give [0, 2^62) probability 1/2 instead of 1/3.
    Rng rng(77);
    const std::uint64_t k = 3ULL << 62;
    const int n = 200000;
    int low = 0;
    for (int i = 0; i < n; ++i) {
      const std::uint64_t x = rng.uniform_int(k);
      REQUIRE(x < k);
      low += x < (1ULL << 62);
    }
    CHECK(std::abs(low - n / 3.0) < 5.0 * std::sqrt(n * (1.0 / 3.0) * (2.0 / 3.0)));
  }
}
