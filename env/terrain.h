#pragma once
// Terrain: height above the simulation's reference ellipsoid (Ellipsoid::Moon())
// and surface normal, at geodetic (lat, lon) and at a point in a landing frame.

#include <Eigen/Core>

#include <string>

#include "env/moon.h"

namespace trnsim {

/// A latitude/longitude box [rad]; lon_min may exceed lon_max across the wrap.
struct GeoBox {
  double lat_min_rad = -kPi / 2;
  double lat_max_rad = kPi / 2;
  double lon_min_rad = -kPi;
  double lon_max_rad = kPi;
  bool global = true;
};

class TerrainSource {
 public:
  virtual ~TerrainSource() = default;
  /// Height [m] above the reference ellipsoid at geodetic (lat, lon) [rad].
  /// Outside the source's coverage the result is NaN.
  virtual double CalcHeight(double lat_rad, double lon_rad) const = 0;
  /// Outward unit normal of the surface, expressed in the local ENU frame at
  /// (lat, lon). The default differentiates CalcHeight over resolution_m().
  virtual Eigen::Vector3d CalcNormalEnu(double lat_rad, double lon_rad) const;
  /// Whether (lat, lon) lies inside the source's coverage.
  virtual bool Covers(double lat_rad, double lon_rad) const = 0;
  /// Coverage.
  virtual GeoBox bounds() const = 0;
  /// Finest grid spacing [m] (at the centre of coverage).
  virtual double resolution_m() const = 0;
  virtual std::string description() const = 0;

  /// Height of the surface below a point given in L (the vertical through the
  /// point's geodetic (lat, lon)).
  double CalcHeightBelow(const LandingFrame& L, const Eigen::Vector3d& p_LQ_L) const;
  /// Height of a point above the terrain: its geodetic altitude minus the
  /// terrain height at its (lat, lon) (REFERENCE.md's definition).
  double CalcHeightAboveTerrain(const Eigen::Vector3d& p_MQ_M) const;
};

}  // namespace trnsim
