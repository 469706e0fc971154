#pragma once
// Confidence intervals for the statistical sensor tests.

#include <cmath>
#include <vector>

namespace trnsim::testing {

/// Quantile of the chi-square distribution with k degrees of freedom, by the
/// Wilson-Hilferty approximation (relative error < 1e-4 for k ~ 1e4).
inline double ChiSquareQuantile(double k, double z) {
  const double c = 2.0 / (9.0 * k);
  const double t = 1.0 - c + z * std::sqrt(c);
  return k * t * t * t;
}

/// The two-sided 99 % z value.
constexpr double kZ99 = 2.5758293035489004;

/// Sample standard deviation (n - 1 in the denominator).
inline double SampleStd(const std::vector<double>& x) {
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double ss = 0.0;
  for (double v : x) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / static_cast<double>(x.size() - 1));
}

/// 99 % confidence interval [lo, hi] of the sample standard deviation of n
/// normal draws with true standard deviation sigma: (n-1) s^2 / sigma^2 ~ chi2(n-1).
struct StdInterval {
  double lo;
  double hi;
};
inline StdInterval SampleStdInterval99(double sigma, size_t n) {
  const double k = static_cast<double>(n - 1);
  return {sigma * std::sqrt(ChiSquareQuantile(k, -kZ99) / k),
          sigma * std::sqrt(ChiSquareQuantile(k, kZ99) / k)};
}

}  // namespace trnsim::testing
