#include "core/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace trnsim {
namespace {

TEST(Rng, SameNameSameSequenceAnyOrder) {
  RngStreams a(42, 7), b(42, 7);
  Rng x = a.Stream("altimeter");
  Rng unused = b.Stream("velocimeter");
  (void)unused.NextU64();
  Rng y = b.Stream("altimeter");
  for (int i = 0; i < 100; ++i) ASSERT_EQ(x.NextU64(), y.NextU64());
}

TEST(Rng, DifferentSeedRunOrNameDiffer) {
  const uint64_t base = RngStreams(1, 0).Stream("a").NextU64();
  EXPECT_NE(base, RngStreams(2, 0).Stream("a").NextU64());
  EXPECT_NE(base, RngStreams(1, 1).Stream("a").NextU64());
  EXPECT_NE(base, RngStreams(1, 0).Stream("b").NextU64());
}

TEST(Rng, KnownFirstValueIsStable) {
  // Pins the derivation so that a change to it (which would change every
  // scenario's output) is noticed.
  Rng r(0);
  EXPECT_EQ(r.NextU64(), 11091344671253066420ULL);
}

TEST(Rng, NormalMomentsWithinSamplingError) {
  Rng r = RngStreams(3, 0).Stream("normal");
  constexpr int kN = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < kN; ++i) {
    const double x = r.Normal();
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / kN, var = sum2 / kN - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(kN));
  EXPECT_NEAR(var, 1.0, 5.0 * std::sqrt(2.0 / kN));
}

TEST(Rng, PoissonMeanAndVariance) {
  Rng r = RngStreams(4, 0).Stream("poisson");
  for (double mean : {0.5, 20.0, 700.0, 5000.0}) {
    constexpr int kN = 20000;
    double sum = 0, sum2 = 0;
    for (int i = 0; i < kN; ++i) {
      const double k = static_cast<double>(r.Poisson(mean));
      sum += k;
      sum2 += k * k;
    }
    const double m = sum / kN, v = sum2 / kN - m * m;
    EXPECT_NEAR(m, mean, 5.0 * std::sqrt(mean / kN)) << mean;
    EXPECT_NEAR(v, mean, 6.0 * mean * std::sqrt(2.0 / kN)) << mean;
  }
}

TEST(Rng, UniformIndexInRange) {
  Rng r(9);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70000; ++i) counts[r.UniformIndex(7)]++;
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}

}  // namespace
}  // namespace trnsim
