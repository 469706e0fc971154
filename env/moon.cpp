#include "env/moon.h"

#include <cmath>

#include "core/errors.h"

namespace trnsim {

Ellipsoid::Ellipsoid(double a, double b) : a_(a), b_(b), e2_(1.0 - (b * b) / (a * a)) {
  TRNSIM_DEMAND(a > 0 && b > 0 && b <= a);
}

const Ellipsoid& Ellipsoid::Moon() {
  static const Ellipsoid moon(MoonConstants::kEquatorialRadius_m, MoonConstants::kPolarRadius_m);
  return moon;
}

Eigen::Vector3d Ellipsoid::CalcCartesian(const Geodetic& g) const {
  const double sl = std::sin(g.lat_rad), cl = std::cos(g.lat_rad);
  const double N = a_ / std::sqrt(1.0 - e2_ * sl * sl);
  return {(N + g.alt_m) * cl * std::cos(g.lon_rad), (N + g.alt_m) * cl * std::sin(g.lon_rad),
          (N * (1.0 - e2_) + g.alt_m) * sl};
}

Geodetic Ellipsoid::CalcGeodetic(const Eigen::Vector3d& p) const {
  // Bowring's iteration on the parametric latitude, written with atan2 so that
  // it is regular at the poles (p -> 0) and the equator. For the Moon's tiny
  // flattening two iterations reach 1e-15 rad; we run until the change in
  // latitude is below 1e-15 (at most 6 passes).
  Geodetic g;
  const double x = p.x(), y = p.y(), z = p.z();
  const double rho = std::hypot(x, y);
  g.lon_rad = (rho == 0.0) ? 0.0 : std::atan2(y, x);
  const double ep2 = (a_ * a_ - b_ * b_) / (b_ * b_);
  double beta = std::atan2(a_ * z, b_ * rho);  // first guess of the parametric latitude
  double lat = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double sb = std::sin(beta), cb = std::cos(beta);
    const double new_lat = std::atan2(z + ep2 * b_ * sb * sb * sb, rho - e2_ * a_ * cb * cb * cb);
    const double delta = std::abs(new_lat - lat);
    lat = new_lat;
    beta = std::atan2(b_ * std::sin(lat), a_ * std::cos(lat));
    if (i > 0 && delta < 1e-15) break;
  }
  g.lat_rad = lat;
  const double sl = std::sin(lat), cl = std::cos(lat);
  const double N = a_ / std::sqrt(1.0 - e2_ * sl * sl);
  // Height along the normal, stable at all latitudes.
  g.alt_m = rho * cl + z * sl - a_ * a_ / N;
  return g;
}

Eigen::Vector3d Ellipsoid::CalcNormal(double lat, double lon) const {
  return {std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon), std::sin(lat)};
}

Eigen::Matrix3d Ellipsoid::CalcRotationEnu(double lat, double lon) const {
  const double sl = std::sin(lat), cl = std::cos(lat), so = std::sin(lon), co = std::cos(lon);
  Eigen::Matrix3d R;
  R.col(0) << -so, co, 0.0;
  R.col(1) << -sl * co, -sl * so, cl;
  R.col(2) << cl * co, cl * so, sl;
  return R;
}

double Ellipsoid::CalcSurfaceRadius(double lat) const {
  return CalcCartesian({lat, 0.0, 0.0}).norm();
}

LandingFrame::LandingFrame(double lat_rad, double lon_rad, const Ellipsoid& ellipsoid)
    : lat_rad_(lat_rad), lon_rad_(WrapLongitude(lon_rad)), ellipsoid_(&ellipsoid) {
  R_ML_ = ellipsoid.CalcRotationEnu(lat_rad_, lon_rad_);
  p_ML_M_ = ellipsoid.CalcCartesian({lat_rad_, lon_rad_, 0.0});
  X_ML_ = MakePose(R_ML_, p_ML_M_);
}

Eigen::Matrix3d CalcRotationIM(double t_s) {
  return RotZ(MoonConstants::kRotationRate_radps * t_s);
}

Eigen::Vector3d MoonAngularVelocity() { return {0.0, 0.0, MoonConstants::kRotationRate_radps}; }

double WrapLongitude(double lon) {
  // remainder() returns x itself for |x| < pi (exactly); skipping the call
  // there is a fast path with the same bits.
  if (lon > -kPi && lon < kPi) return lon;
  double w = std::remainder(lon, 2.0 * kPi);  // in [-pi, pi]
  if (w <= -kPi) w += 2.0 * kPi;
  return w;
}

}  // namespace trnsim
