#pragma once
// Analytic terrains for the Embree scene and LIDAR tests: a plane
// and a sphere in M written as heights above the simulation's ellipsoid, so the
// hit of any ray has a closed form. Cartesian(lat, lon, h) is linear in h along
// the ellipsoid normal up(lat, lon): p(h) = p(0) + h up, which gives h directly.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <string>

#include "env/terrain.h"

namespace trnsim::testing {

/// The plane n . (p - q) = 0 in M (n unit), over a lat/lon box.
class PlaneTerrainM : public TerrainSource {
 public:
  PlaneTerrainM(const Eigen::Vector3d& n_M, const Eigen::Vector3d& q_M, GeoBox box,
                double resolution_m = 5.0)
      : n_M_(n_M.normalized()), q_M_(q_M), box_(box), resolution_m_(resolution_m) {}
  double CalcHeight(double lat, double lon) const override {
    if (!Covers(lat, lon)) return std::numeric_limits<double>::quiet_NaN();
    const Ellipsoid& e = Ellipsoid::Moon();
    const Eigen::Vector3d p0 = e.CalcCartesian({lat, lon, 0.0});
    const Eigen::Vector3d up = e.CalcNormal(lat, lon);
    return n_M_.dot(q_M_ - p0) / n_M_.dot(up);
  }
  bool Covers(double lat, double lon) const override {
    return box_.global || (lat >= box_.lat_min_rad && lat <= box_.lat_max_rad &&
                           lon >= box_.lon_min_rad && lon <= box_.lon_max_rad);
  }
  GeoBox bounds() const override { return box_; }
  double resolution_m() const override { return resolution_m_; }
  std::string description() const override { return "plane in M"; }
  /// Closed-form range along a unit direction (NaN when parallel or behind).
  double Range(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    const double t = n_M_.dot(q_M_ - o) / n_M_.dot(d);
    return t >= 0 ? t : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  Eigen::Vector3d n_M_, q_M_;
  GeoBox box_;
  double resolution_m_;
};

/// The sphere |p| = radius about the Moon's centre.
class SphereTerrainM : public TerrainSource {
 public:
  explicit SphereTerrainM(double radius_m, GeoBox box = {}, double resolution_m = 5.0)
      : radius_m_(radius_m), box_(box), resolution_m_(resolution_m) {}
  double CalcHeight(double lat, double lon) const override {
    if (!Covers(lat, lon)) return std::numeric_limits<double>::quiet_NaN();
    const Ellipsoid& e = Ellipsoid::Moon();
    const Eigen::Vector3d p0 = e.CalcCartesian({lat, lon, 0.0});
    const Eigen::Vector3d up = e.CalcNormal(lat, lon);
    const double b = p0.dot(up);
    return -b + std::sqrt(b * b - p0.squaredNorm() + radius_m_ * radius_m_);
  }
  bool Covers(double lat, double lon) const override {
    return box_.global || (lat >= box_.lat_min_rad && lat <= box_.lat_max_rad &&
                           lon >= box_.lon_min_rad && lon <= box_.lon_max_rad);
  }
  GeoBox bounds() const override { return box_; }
  double resolution_m() const override { return resolution_m_; }
  std::string description() const override { return "sphere"; }
  /// Closed-form first intersection along a unit direction (NaN on a miss).
  double Range(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    const double b = o.dot(d);
    const double c = o.squaredNorm() - radius_m_ * radius_m_;
    const double disc = b * b - c;
    if (disc < 0) return std::numeric_limits<double>::quiet_NaN();
    const double t = -b - std::sqrt(disc);
    return t >= 0 ? t : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  double radius_m_;
  GeoBox box_;
  double resolution_m_;
};

/// Wraps a source and cuts a circular hole (NaN) of the given angular radius
/// around (lat, lon): a DEM with missing data.
class HoleyTerrain : public TerrainSource {
 public:
  HoleyTerrain(const TerrainSource& inner, double lat, double lon, double radius_rad)
      : inner_(inner), lat_(lat), lon_(lon), radius_rad_(radius_rad) {}
  double CalcHeight(double lat, double lon) const override {
    const double dx = (lon - lon_) * std::cos(lat_), dy = lat - lat_;
    if (dx * dx + dy * dy < radius_rad_ * radius_rad_) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    return inner_.CalcHeight(lat, lon);
  }
  bool Covers(double lat, double lon) const override { return inner_.Covers(lat, lon); }
  GeoBox bounds() const override { return inner_.bounds(); }
  double resolution_m() const override { return inner_.resolution_m(); }
  std::string description() const override { return "holey"; }

 private:
  const TerrainSource& inner_;
  double lat_, lon_, radius_rad_;
};

}  // namespace trnsim::testing
