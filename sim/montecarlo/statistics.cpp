#include "sim/montecarlo/statistics.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "core/errors.h"

namespace trnsim {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Standard-normal quantile (Acklam's rational approximation, |error| < 1.2e-9
// after one Halley step).
double NormalQuantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double plow = 0.02425;
  double x = 0.0;
  if (p < plow) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - plow) {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}
}  // namespace

double CalcPercentile(std::vector<double> x, double q) {
  if (x.empty()) return kNaN;
  std::sort(x.begin(), x.end());
  const double pos = (static_cast<double>(x.size()) - 1.0) * std::clamp(q, 0.0, 100.0) / 100.0;
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, x.size() - 1);
  const double f = pos - static_cast<double>(lo);
  return x[lo] + f * (x[hi] - x[lo]);
}

SampleStats CalcSampleStats(const std::vector<double>& x) {
  SampleStats s;
  s.count = static_cast<int>(x.size());
  if (x.empty()) {
    s.mean = s.sigma = s.min = s.p50 = s.p99 = s.max = kNaN;
    return s;
  }
  double sum = 0.0;
  for (double v : x) sum += v;
  s.mean = sum / static_cast<double>(x.size());
  double ss = 0.0;
  for (double v : x) ss += (v - s.mean) * (v - s.mean);
  s.sigma = x.size() > 1 ? std::sqrt(ss / static_cast<double>(x.size() - 1)) : 0.0;
  s.min = *std::min_element(x.begin(), x.end());
  s.max = *std::max_element(x.begin(), x.end());
  s.p50 = CalcPercentile(x, 50.0);
  s.p99 = CalcPercentile(x, 99.0);
  return s;
}

ErrorEllipse CalcErrorEllipse(const std::vector<Eigen::Vector2d>& points, double k_sigma) {
  ErrorEllipse e;
  if (points.empty()) {
    e.mean.setConstant(kNaN);
    e.covariance.setConstant(kNaN);
    e.semi_major_m = e.semi_minor_m = e.angle_deg = kNaN;
    return e;
  }
  for (const auto& p : points) e.mean += p;
  e.mean /= static_cast<double>(points.size());
  if (points.size() > 1) {
    for (const auto& p : points) e.covariance += (p - e.mean) * (p - e.mean).transpose();
    e.covariance /= static_cast<double>(points.size() - 1);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(e.covariance);
  const Eigen::Vector2d lambda = es.eigenvalues().cwiseMax(0.0);  // ascending
  e.semi_major_m = k_sigma * std::sqrt(lambda[1]);
  e.semi_minor_m = k_sigma * std::sqrt(lambda[0]);
  const Eigen::Vector2d axis = es.eigenvectors().col(1);
  double angle = std::atan2(axis.y(), axis.x()) * 180.0 / M_PI;
  if (angle <= -90.0) angle += 180.0;
  if (angle > 90.0) angle -= 180.0;
  e.angle_deg = (lambda[1] - lambda[0] <= 1e-12 * std::max(lambda[1], 1e-300)) ? 0.0 : angle;
  return e;
}

double ChiSquareQuantile(double k, double z) {
  const double c = 2.0 / (9.0 * k);
  const double t = 1.0 - c + z * std::sqrt(c);
  return k * t * t * t;
}

NeesBand CalcNeesBand(int runs, int dim, double probability) {
  const double k = static_cast<double>(runs) * dim;
  const double z = NormalQuantile(0.5 + 0.5 * probability);
  return {ChiSquareQuantile(k, -z) / runs, ChiSquareQuantile(k, z) / runs};
}

double CalcMeanNees(const std::filesystem::path& estimate_csv) {
  std::ifstream in(estimate_csv);
  if (!in) throw DataError(estimate_csv, "cannot open the navigation record");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) header.push_back(f);
  }
  const auto col = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw DataError(estimate_csv, "no column " + name);
    return static_cast<int>(it - header.begin());
  };
  const char* sig[] = {"px_3sigma_m",   "py_3sigma_m",   "pz_3sigma_m",
                       "vx_3sigma_mps", "vy_3sigma_mps", "vz_3sigma_mps"};
  const char* err[] = {"err_px_m",   "err_py_m",   "err_pz_m",
                       "err_vx_mps", "err_vy_mps", "err_vz_mps"};
  int sig_col[6], err_col[6];
  for (int k = 0; k < 6; ++k) {
    sig_col[k] = col(sig[k]);
    err_col[k] = col(err[k]);
  }
  const int valid_col = col("valid");
  double sum = 0.0;
  long n = 0;
  long row = 1;
  std::vector<std::string> f;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    f.clear();
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    if (f.size() != header.size()) {
      throw DataError(estimate_csv, "row " + std::to_string(row) + " has " +
                                        std::to_string(f.size()) + " fields, expected " +
                                        std::to_string(header.size()));
    }
    if (f[valid_col] != "1") continue;
    double nees = 0.0;
    bool ok = true;
    for (int k = 0; k < 6 && ok; ++k) {
      const double s = std::stod(f[sig_col[k]]) / 3.0;
      const double e = std::stod(f[err_col[k]]);
      if (!(s > 0.0)) {
        ok = false;
      } else {
        nees += (e / s) * (e / s);
      }
    }
    if (!ok) continue;
    sum += nees;
    ++n;
  }
  return n > 0 ? sum / static_cast<double>(n) : kNaN;
}

}  // namespace trnsim
