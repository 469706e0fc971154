#include "render/ray_march.h"

#include <algorithm>
#include <cmath>

namespace trnsim {

TerrainRayMarcher::TerrainRayMarcher(const TerrainSource& terrain, RayMarchConfig config)
    : terrain_(terrain), config_(config) {}

double TerrainRayMarcher::CalcHeightAboveTerrain(const Eigen::Vector3d& p_MQ_M) const {
  const Geodetic g = Ellipsoid::Moon().CalcGeodetic(p_MQ_M);
  return g.alt_m - terrain_.CalcHeight(g.lat_rad, g.lon_rad);
}

RayHit TerrainRayMarcher::CastRay(const Ray& ray) const {
  RayHit result;  // hit == false, NaN fields
  const double dir_norm = ray.dir_M.norm();
  if (!(dir_norm > 0.0) || !std::isfinite(dir_norm) || !ray.origin_M.allFinite()) return result;
  const Eigen::Vector3d d = ray.dir_M / dir_norm;
  const Eigen::Vector3d& o = ray.origin_M;
  const Ellipsoid& ellipsoid = Ellipsoid::Moon();
  const double max_range = ray.max_range_m;
  if (!(max_range >= 0.0)) return result;

  // Height above terrain along the ray; also reports the geodetic altitude.
  double alt_m = 0.0;
  auto f = [&](double s) {
    const Geodetic g = ellipsoid.CalcGeodetic(o + s * d);
    alt_m = g.alt_m;
    return g.alt_m - terrain_.CalcHeight(g.lat_rad, g.lon_rad);
  };

  const double min_step =
      std::max(config_.min_step_resolution_fraction * terrain_.resolution_m(), 1e-3);
  double s0 = 0.0;
  double f0 = f(s0);
  if (std::isnan(f0)) return result;  // origin outside the terrain's coverage
  double s1 = 0.0;
  double f1 = f0;
  bool bracketed = f0 <= 0.0;  // origin on or below the surface: hit at range 0
  for (int step = 0; !bracketed && step < config_.max_steps; ++step) {
    // A ray leaving the Moon above the ceiling can never come back down.
    const Eigen::Vector3d p = o + s0 * d;
    if (alt_m > config_.ceiling_altitude_m && p.dot(d) >= 0.0) return result;
    if (s0 >= max_range) return result;
    const double h_step = std::clamp(config_.step_fraction * f0, min_step, config_.max_step_m);
    s1 = std::min(s0 + h_step, max_range);
    f1 = f(s1);
    if (std::isnan(f1)) return result;  // the ray left the terrain's coverage
    if (f1 <= 0.0) {
      bracketed = true;
      break;
    }
    s0 = s1;
    f0 = f1;
  }
  if (!bracketed) return result;

  double s_hit = 0.0;
  if (f0 > 0.0) {
    // Refine the crossing in [a, b] (f(a) > 0 >= f(b)) by the Illinois variant
    // of regula falsi, with a bisection step whenever the bracket failed to
    // halve, so the bracket shrinks at least geometrically.
    double a = s0, fa = f0, b = s1, fb = f1;
    int side = 0;
    double last_width = b - a;
    bool force_bisect = false;
    for (int it = 0; it < 200 && b - a > config_.tolerance_m && fb != 0.0; ++it) {
      double c = force_bisect ? 0.5 * (a + b) : (a * fb - b * fa) / (fb - fa);
      if (!(c > a && c < b)) c = 0.5 * (a + b);
      const double fc = f(c);
      if (std::isnan(fc)) return result;
      if (fc > 0.0) {
        a = c;
        fa = fc;
        if (side == -1) fb *= 0.5;
        side = -1;
      } else {
        b = c;
        fb = fc;
        if (side == +1) fa *= 0.5;
        side = +1;
      }
      const double width = b - a;
      force_bisect = width > 0.5 * last_width;
      last_width = width;
    }
    s_hit = b;  // on or just below the surface; within tolerance_m of the crossing
  } else {
    s_hit = s1;  // == 0 when the origin is on or below the surface
  }

  const Eigen::Vector3d p_MQ_M = o + s_hit * d;
  const Geodetic g = ellipsoid.CalcGeodetic(p_MQ_M);
  result.hit = true;
  result.range_m = s_hit;
  result.p_MQ_M = p_MQ_M;
  result.normal_M = ellipsoid.CalcRotationEnu(g.lat_rad, g.lon_rad) *
                    terrain_.CalcNormalEnu(g.lat_rad, g.lon_rad);
  return result;
}

}  // namespace trnsim
