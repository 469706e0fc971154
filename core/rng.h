#pragma once
// Deterministic random streams.
//
// Every random draw in trnsim comes from a named stream derived from
// (scenario seed, run index, stream name):
//
//   RngStreams streams(seed, run_index);
//   Rng rng = streams.Stream("altimeter");
//
// The stream key is seed, run index and the 64-bit FNV-1a hash of the name,
// mixed with SplitMix64 into the 256-bit state of a xoshiro256** generator.
// Streams are independent of the order in which they are created, of thread
// counts and of MPI ranks. The distributions (uniform, normal, Poisson) are
// implemented here rather than taken from <random>, whose distribution
// algorithms are implementation-defined: the same seed gives the same numbers
// with any standard library.

#include <array>
#include <cstdint>
#include <string_view>

namespace trnsim {

/// xoshiro256** (Blackman & Vigna) with trnsim's own distributions.
class Rng {
 public:
  /// Seeds the state from one 64-bit key via SplitMix64.
  explicit Rng(uint64_t key);

  uint64_t NextU64();
  /// Uniform in [0, 1) with 53 random bits.
  double Uniform();
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Uniform integer in [0, n) (n > 0), unbiased (Lemire's method).
  uint64_t UniformIndex(uint64_t n);
  /// Standard normal N(0, 1) (Marsaglia polar method, no cached pair).
  double Normal();
  /// Normal with mean and standard deviation.
  double Normal(double mean, double sigma) { return mean + sigma * Normal(); }
  /// Poisson with the given mean (>= 0): inversion for small means, normal
  /// approximation with continuity correction above 1e3 (relative error of the
  /// variance < 1e-3 there).
  int64_t Poisson(double mean);

 private:
  std::array<uint64_t, 4> s_{};
};

/// Source of named streams for one run of one scenario.
class RngStreams {
 public:
  RngStreams(uint64_t seed, uint64_t run_index) : seed_(seed), run_index_(run_index) {}
  /// The stream for `name`; the same name always gives the same sequence.
  Rng Stream(std::string_view name) const;
  uint64_t seed() const { return seed_; }
  uint64_t run_index() const { return run_index_; }

 private:
  uint64_t seed_;
  uint64_t run_index_;
};

/// 64-bit FNV-1a hash (used for stream names).
uint64_t Fnv1a64(std::string_view text);

}  // namespace trnsim
