#pragma once
// Seeded, platform-independent random numbers. Distributions are implemented here (not with
// <random>'s, whose outputs differ between standard libraries) so a seed gives the same bytes
// everywhere.

#include <cstdint>

namespace refold {

/// splitmix64: mixes a seed and a stream id into independent generator states.
uint64_t SplitMix64(uint64_t x);

class Rng {
 public:
  /// Independent stream `stream` of seed `seed` (e.g. stream = sequence index).
  explicit Rng(uint64_t seed, uint64_t stream = 0);

  uint64_t NextU64();
  /// Uniform in [0, 1).
  double Uniform();
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Uniform integer in [0, n); n > 0.
  uint64_t Below(uint64_t n);
  /// Standard normal (Box-Muller, no caching so draws depend only on the stream position).
  double Normal();
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }

 private:
  uint64_t s_[4];  // xoshiro256**
};

}  // namespace refold
