#pragma once
// Terrain: height above the simulation's reference ellipsoid (Ellipsoid::Moon())
// and surface normal, at geodetic (lat, lon) and at a point in a landing frame.

#include <Eigen/Core>

#include <limits>
#include <string>

#include "env/moon.h"

namespace trnsim {

class GeoRaster;  // env/geo_raster.h
struct GeoGrid;   // env/geo_raster.h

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
  /// Height for a grid with posts `spacing_m` apart: sources with detail at
  /// every scale leave out what such posts cannot hold (env/world_detail.h);
  /// the default is CalcHeight.
  virtual double CalcHeightAt(double lat_rad, double lon_rad, double spacing_m) const {
    (void)spacing_m;
    return CalcHeight(lat_rad, lon_rad);
  }
  /// Prepares what CalcHeightAt will read at every post of `grid` for
  /// `spacing_m`, over `threads` threads: sources with a tile cache make the
  /// missing tiles there, each one once, so that threads sampling neighbouring
  /// rows do not make the same tile twice. The default does nothing.
  virtual void PrefetchGrid(const GeoGrid& grid, double spacing_m, int threads) const {
    (void)grid;
    (void)spacing_m;
    (void)threads;
  }
  /// Distance [m] from (lat, lon) to the edge of the coverage, for sources
  /// whose coverage is not their lat/lon box (NaN: use bounds()).
  virtual double CalcEdgeDistance_m(double lat_rad, double lon_rad) const {
    (void)lat_rad;
    (void)lon_rad;
    return std::numeric_limits<double>::quiet_NaN();
  }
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
  /// terrain height at its (lat, lon) (REFERENCE.md's definition). Over a
  /// source with levels of detail the height comes from posts 1 % of the
  /// height above terrain apart (exact below 100 resolution_m()): a vehicle
  /// at 10 km does not pay for 10 cm of detail it cannot resolve, and the
  /// detail left out is a fraction of a per cent of the height.
  double CalcHeightAboveTerrain(const Eigen::Vector3d& p_MQ_M) const;
  /// Whether CalcHeightAt depends on its spacing (procedural detail).
  virtual bool has_levels_of_detail() const { return false; }

  /// The raster behind this source when its values already are heights above
  /// the simulation's ellipsoid on geodetic lat/lon posts (zero-copy access for
  /// mesh builders); nullptr otherwise (then sample with SampleTerrain() of
  /// env/geo_raster.h).
  virtual const GeoRaster* ellipsoidal_raster() const { return nullptr; }
};

/// The bare reference ellipsoid: height 0 everywhere, normal (0, 0, 1).
class EllipsoidTerrain final : public TerrainSource {
 public:
  EllipsoidTerrain() = default;
  double CalcHeight(double, double) const override { return 0.0; }
  Eigen::Vector3d CalcNormalEnu(double, double) const override { return Eigen::Vector3d::UnitZ(); }
  bool Covers(double, double) const override { return true; }
  GeoBox bounds() const override { return GeoBox{}; }
  double resolution_m() const override { return 1.0e4; }
  std::string description() const override { return "ellipsoid (h = 0)"; }
};

}  // namespace trnsim
