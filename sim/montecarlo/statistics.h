#pragma once
// Statistics of a Monte Carlo campaign: moments, percentiles, the error
// ellipse of the landing points, the chi-square band of the mean NEES, and the
// NEES of one run's navigation record.

#include <Eigen/Core>

#include <filesystem>
#include <vector>

namespace trnsim {

/// Mean, sample standard deviation (n - 1), percentiles and maximum of a sample.
struct SampleStats {
  int count = 0;
  double mean = 0.0;
  double sigma = 0.0;  ///< 0 for fewer than two values
  double min = 0.0;
  double p50 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
};
/// NaN everywhere but count for an empty sample.
SampleStats CalcSampleStats(const std::vector<double>& x);

/// Percentile q in [0, 100] by linear interpolation between order statistics
/// (position (n - 1) q / 100: numpy's default). NaN for an empty sample.
double CalcPercentile(std::vector<double> x, double q);

/// The k-sigma ellipse of 2-D points (east, north): the mean, the sample
/// covariance (n - 1), semi-axes k sqrt(eigenvalues) (major first) and the
/// major axis' angle from east towards north, in (-90, 90] degrees. For a
/// Gaussian the 3-sigma ellipse holds 1 - exp(-9/2) = 98.9 % of the points.
struct ErrorEllipse {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
  double semi_major_m = 0.0;
  double semi_minor_m = 0.0;
  double angle_deg = 0.0;
};
ErrorEllipse CalcErrorEllipse(const std::vector<Eigen::Vector2d>& points, double k_sigma = 3.0);

/// Quantile of chi-square(k) at the standard-normal quantile z (Wilson-Hilferty).
double ChiSquareQuantile(double k, double z);

/// The two-sided band of the mean NEES of `runs` runs of a `dim`-state
/// filter: runs * mean ~ chi-square(runs * dim) (REFERENCE.md "Filter
/// consistency"), at probability `probability` (0.95: z = 1.96).
struct NeesBand {
  double lo = 0.0;
  double hi = 0.0;
};
NeesBand CalcNeesBand(int runs, int dim, double probability = 0.95);

/// The mean over the valid rows of nav/estimate.csv of the NEES
/// e^T P^-1 e over the 6 position and velocity states, with P diagonal from
/// the recorded 3-sigma columns (the record holds no cross-covariances). NaN
/// when no row has a positive covariance (perfect navigation: zero
/// covariance, NEES undefined). Throws DataError for a malformed file.
double CalcMeanNees(const std::filesystem::path& estimate_csv);

}  // namespace trnsim
