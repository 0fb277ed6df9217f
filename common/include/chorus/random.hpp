#pragma once
#include <cmath>
#include <cstdint>
#include <random>

namespace chorus {

/// Mixes a 64-bit value (splitmix64 finalizer); used to derive independent stream seeds.
inline std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// Named random streams of one run, so that e.g. the environment and the actor's action
/// draws never share a generator.
enum class Stream : std::uint64_t { kEnvironment = 1, kActor = 2, kEvaluation = 3, kLearner = 4 };

/// Seed of one stream of one trial of a run seeded with `seed`. The distributed actor with
/// `--seed S` uses trial 0, so it reproduces trial 0 of `chorus-experiment --seed S`.
inline std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t trial, Stream stream) {
  return mix_seed(mix_seed(mix_seed(seed) ^ trial) ^ static_cast<std::uint64_t>(stream));
}

/// Explicitly seeded random generator. All draws are implemented here (not by the
/// implementation-defined std distributions), so one seed gives the same numbers bit for bit
/// with any standard library.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  /// Uniform double in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

  /// Uniform integer in [0, n), n > 0 (Lemire-free rejection to stay unbiased).
  std::uint64_t uniform_int(std::uint64_t n) {
    const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % n);
    std::uint64_t x;
    do {
      x = engine_();
    } while (x >= limit);
    return x % n;
  }

  /// Standard normal draw (Marsaglia polar method; the spare value is kept).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace chorus
