#pragma once
// Analytic terrains for the ray-march, sensor and terrain-map tests.

#include <cmath>
#include <limits>
#include <string>

#include "env/terrain.h"

namespace trnsim::testing {

/// Constant height above the ellipsoid (0: the ellipsoid itself), global coverage.
class ConstantTerrain : public TerrainSource {
 public:
  explicit ConstantTerrain(double height_m, double resolution_m = 10.0)
      : height_m_(height_m), resolution_m_(resolution_m) {}
  double CalcHeight(double, double) const override { return height_m_; }
  bool Covers(double, double) const override { return true; }
  GeoBox bounds() const override { return {}; }
  double resolution_m() const override { return resolution_m_; }
  std::string description() const override { return "constant"; }

 private:
  double height_m_;
  double resolution_m_;
};

/// A paraboloid bowl h = -depth (1 - r^2 / R^2) for r < R (0 outside) centred
/// at (lat, lon) = (0, 0), with r measured in the local tangent metric
/// (east = a lon, north = a lat at the equator). Coverage: |lat|, |lon| < 0.1 rad.
class CraterTerrain : public TerrainSource {
 public:
  CraterTerrain(double radius_m, double depth_m) : radius_m_(radius_m), depth_m_(depth_m) {}
  double CalcHeight(double lat, double lon) const override {
    if (!Covers(lat, lon)) return std::numeric_limits<double>::quiet_NaN();
    const double a = Ellipsoid::Moon().a();
    const double e = a * lon * std::cos(lat);
    const double n = a * lat;
    const double r2 = e * e + n * n;
    if (r2 >= radius_m_ * radius_m_) return 0.0;
    return -depth_m_ * (1.0 - r2 / (radius_m_ * radius_m_));
  }
  bool Covers(double lat, double lon) const override {
    return std::abs(lat) < 0.1 && std::abs(lon) < 0.1;
  }
  GeoBox bounds() const override { return {-0.1, 0.1, -0.1, 0.1, false}; }
  double resolution_m() const override { return 5.0; }
  std::string description() const override { return "crater"; }
  double radius_m() const { return radius_m_; }
  double depth_m() const { return depth_m_; }

 private:
  double radius_m_;
  double depth_m_;
};

}  // namespace trnsim::testing
