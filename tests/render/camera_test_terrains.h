#pragma once
// Analytic terrains for the camera tests, defined in the landing frame L of a
// site: h(lat, lon) = f(east, north) where (east, north) are the L coordinates
// of the ellipsoid point at (lat, lon).

#include <cmath>
#include <functional>
#include <string>
#include <utility>

#include "env/moon.h"
#include "env/terrain.h"

namespace trnsim::testing {

class LocalFunctionTerrain : public TerrainSource {
 public:
  LocalFunctionTerrain(const LandingFrame& L, std::function<double(double, double)> f,
                       double half_width_m, double resolution_m, std::string name)
      : L_(L),
        f_(std::move(f)),
        half_width_m_(half_width_m),
        resolution_m_(resolution_m),
        name_(std::move(name)) {}

  double CalcHeight(double lat, double lon) const override {
    const Eigen::Vector3d p = L_.ToL(L_.ellipsoid().CalcCartesian({lat, lon, 0.0}));
    if (std::abs(p.x()) > half_width_m_ || std::abs(p.y()) > half_width_m_) {
      return std::nan("");
    }
    return f_(p.x(), p.y());
  }
  bool Covers(double lat, double lon) const override { return std::isfinite(CalcHeight(lat, lon)); }
  GeoBox bounds() const override {
    const double d = half_width_m_ / L_.ellipsoid().a();
    return {L_.lat_rad() - d, L_.lat_rad() + d, L_.lon_rad() - d / std::cos(L_.lat_rad()),
            L_.lon_rad() + d / std::cos(L_.lat_rad()), false};
  }
  double resolution_m() const override { return resolution_m_; }
  std::string description() const override { return name_; }

 private:
  LandingFrame L_;
  std::function<double(double, double)> f_;
  double half_width_m_;
  double resolution_m_;
  std::string name_;
};

/// A paraboloid bowl of radius R and depth d centred at the site, in a flat
/// plane at height 0: h = d (r^2 / R^2 - 1) for r < R.
inline double ParaboloidCrater(double x, double y, double R, double d) {
  const double r2 = x * x + y * y;
  return r2 < R * R ? d * (r2 / (R * R) - 1.0) : 0.0;
}

/// Gentle hills plus a smooth Gaussian crater (no slope discontinuities).
inline double SmoothHills(double x, double y) {
  const double r2 = (x - 40.0) * (x - 40.0) + (y + 30.0) * (y + 30.0);
  return 12.0 * std::sin(x / 70.0) * std::cos(y / 90.0) + 4.0 * std::sin((x + 2 * y) / 35.0) -
         15.0 * std::exp(-r2 / (2.0 * 45.0 * 45.0)) + 100.0;
}

}  // namespace trnsim::testing
