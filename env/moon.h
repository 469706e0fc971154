#pragma once
// The Moon as a body: the reference ellipsoid of REFERENCE.md (Table 1),
// rotation, Moon-fixed Cartesian <-> geodetic conversions and the landing
// frame L (East-North-Up) at a site.
//
// Geodetic latitude is measured from the ellipsoid normal; longitude is east,
// in radians, in (-pi, pi]; altitude is the height above the ellipsoid along
// its normal.

#include <Eigen/Core>

#include "core/frames.h"

namespace trnsim {

/// Constants of the lunar model (REFERENCE.md, Table 1).
struct MoonConstants {
  static constexpr double kEquatorialRadius_m = 1738540.0;
  static constexpr double kPolarRadius_m = 1738000.0;
  static constexpr double kRotationRate_radps = 2.661699e-6;
  static constexpr double kGM_m3ps2 = 4.902801056e12;
  /// Radius of the sphere LOLA LDEM products are referenced to.
  static constexpr double kLolaSphereRadius_m = 1737400.0;
};

struct Geodetic {
  double lat_rad = 0.0;
  double lon_rad = 0.0;
  double alt_m = 0.0;
};

/// An oblate reference ellipsoid with geodetic conversions.
class Ellipsoid {
 public:
  Ellipsoid(double equatorial_radius_m, double polar_radius_m);
  /// The simulation's ellipsoid (Table 1).
  static const Ellipsoid& Moon();

  double a() const { return a_; }
  double b() const { return b_; }
  double flattening() const { return (a_ - b_) / a_; }
  double e2() const { return e2_; }

  /// p_MQ_M of the point at (lat, lon, alt).
  Eigen::Vector3d CalcCartesian(const Geodetic& g) const;
  /// (lat, lon, alt) of p_MQ_M; accurate to well below 1 mm everywhere,
  /// including the poles and the centre region (|p| > 1 km).
  Geodetic CalcGeodetic(const Eigen::Vector3d& p_MQ_M) const;
  /// Outward unit normal of the ellipsoid at (lat, lon), in M.
  Eigen::Vector3d CalcNormal(double lat_rad, double lon_rad) const;
  /// R_ML: columns are East, North, Up at (lat, lon), expressed in M.
  Eigen::Matrix3d CalcRotationEnu(double lat_rad, double lon_rad) const;
  /// Distance from the centre to the surface at geodetic latitude lat.
  double CalcSurfaceRadius(double lat_rad) const;

 private:
  double a_;
  double b_;
  double e2_;
};

/// The landing frame L at a site: origin on the reference ellipsoid at the
/// site's geodetic (lat, lon), x East, y North, z Up (along the ellipsoid normal).
class LandingFrame {
 public:
  LandingFrame(double lat_rad, double lon_rad, const Ellipsoid& ellipsoid = Ellipsoid::Moon());

  double lat_rad() const { return lat_rad_; }
  double lon_rad() const { return lon_rad_; }
  const Ellipsoid& ellipsoid() const { return *ellipsoid_; }
  /// X_ML: pose of L in M.
  const Pose& X_ML() const { return X_ML_; }
  const Eigen::Matrix3d& R_ML() const { return R_ML_; }
  const Eigen::Vector3d& p_ML_M() const { return p_ML_M_; }

  Eigen::Vector3d ToM(const Eigen::Vector3d& p_LQ_L) const { return p_ML_M_ + R_ML_ * p_LQ_L; }
  Eigen::Vector3d ToL(const Eigen::Vector3d& p_MQ_M) const {
    return R_ML_.transpose() * (p_MQ_M - p_ML_M_);
  }
  /// Geodetic coordinates of a point given in L.
  Geodetic GeodeticOfL(const Eigen::Vector3d& p_LQ_L) const {
    return ellipsoid_->CalcGeodetic(ToM(p_LQ_L));
  }

 private:
  double lat_rad_;
  double lon_rad_;
  const Ellipsoid* ellipsoid_;  // not owned; Ellipsoid::Moon() lives for the program
  Eigen::Matrix3d R_ML_;
  Eigen::Vector3d p_ML_M_;
  Pose X_ML_;
};

/// Rotation R_IM of the Moon-fixed frame relative to the inertial frame I at
/// t seconds after the epoch (I and M aligned at t = 0; M spins about +z).
Eigen::Matrix3d CalcRotationIM(double t_s);
/// Angular velocity of M in I, expressed in M (= in I): [0, 0, omega].
Eigen::Vector3d MoonAngularVelocity();

/// Wraps a longitude to (-pi, pi].
double WrapLongitude(double lon_rad);

}  // namespace trnsim
