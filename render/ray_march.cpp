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
  double spacing = 0.0;  // > 0: the level of detail while marching
  auto f = [&](double s) {
    const Geodetic g = ellipsoid.CalcGeodetic(o + s * d);
    alt_m = g.alt_m;
    return g.alt_m - (spacing > 0.0 ? terrain_.CalcHeightAt(g.lat_rad, g.lon_rad, spacing)
                                    : terrain_.CalcHeight(g.lat_rad, g.lon_rad));
  };
  const double res = terrain_.resolution_m();
  const bool lod = config_.lod_fraction > 0.0;
  // The surface the crossing is solved on at range s (0: CalcHeight).
  auto full_level = [&](double s) {
    return lod && config_.footprint_rad * s > res ? config_.footprint_rad * s : 0.0;
  };
  auto set_level = [&](double height, double s) {
    const double l = std::max(lod ? config_.lod_fraction * height : 0.0, full_level(s));
    spacing = l > res ? l : 0.0;
  };

  const double min_step =
      std::max(config_.min_step_resolution_fraction * terrain_.resolution_m(), 1e-3);
  double s0 = 0.0;
  if (lod) {
    // The first level from the height above a coarse version of the surface.
    spacing = std::max(res, 1000.0);
    set_level(f(0.0), 0.0);
  }
  double f0 = f(s0);
  if (std::isnan(f0)) return result;  // origin outside the terrain's coverage
  if (f0 <= 0.0 && spacing > full_level(0.0)) {
    spacing = full_level(0.0);
    f0 = f(s0);
  }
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
    if (f1 <= 0.0 && spacing > full_level(s1)) {
      // Crossed on a coarse level: the full surface decides.
      spacing = full_level(s1);
      const double f0_full = f(s0), f1_full = f(s1);
      if (std::isnan(f0_full) || std::isnan(f1_full)) return result;
      if (f0_full <= 0.0) {
        // The full surface stands above the coarse one before s0: march it
        // from the start without levels.
        RayMarchConfig c = config_;
        c.lod_fraction = 0.0;
        return TerrainRayMarcher(terrain_, c).CastRay(ray);
      }
      f0 = f0_full;
      f1 = f1_full;
      if (f1 > 0.0) {
        s0 = s1;
        f0 = f1;
        set_level(f0, s0);
        continue;
      }
    }
    if (f1 <= 0.0) {
      bracketed = true;
      break;
    }
    s0 = s1;
    f0 = f1;
    if (lod) set_level(f0, s0);
  }
  // Refinement on the full surface of the bracket (a fixed level, so that f
  // stays one function).
  if (bracketed && lod && spacing != full_level(s1)) {
    spacing = full_level(s1);
    f0 = f(s0);
    f1 = f(s1);
    if (std::isnan(f0) || std::isnan(f1)) return result;
    if ((f0 <= 0.0 && s0 > 0.0) || f1 > 0.0) {
      RayMarchConfig c = config_;
      c.lod_fraction = 0.0;
      return TerrainRayMarcher(terrain_, c).CastRay(ray);
    }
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
  const double level = full_level(s_hit);
  Eigen::Vector3d n_enu;
  if (level > 0.0) {
    // The normal of the surface the crossing was solved on: central
    // differences over its posts.
    const double r = ellipsoid.a();
    const double dlat = level / r, dlon = level / (r * std::max(std::cos(g.lat_rad), 1e-9));
    const double he = terrain_.CalcHeightAt(g.lat_rad, g.lon_rad + dlon, level);
    const double hw = terrain_.CalcHeightAt(g.lat_rad, g.lon_rad - dlon, level);
    const double hn = terrain_.CalcHeightAt(g.lat_rad + dlat, g.lon_rad, level);
    const double hs = terrain_.CalcHeightAt(g.lat_rad - dlat, g.lon_rad, level);
    n_enu = Eigen::Vector3d(-(he - hw) / (2.0 * level), -(hn - hs) / (2.0 * level), 1.0);
    if (!n_enu.allFinite()) n_enu = terrain_.CalcNormalEnu(g.lat_rad, g.lon_rad);
    n_enu.normalize();
  } else {
    n_enu = terrain_.CalcNormalEnu(g.lat_rad, g.lon_rad);
  }
  result.normal_M = ellipsoid.CalcRotationEnu(g.lat_rad, g.lon_rad) * n_enu;
  return result;
}

}  // namespace trnsim
