#include "render/ray_march.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/frames.h"
#include "env/moon.h"
#include "env/procedural.h"
#include "tests/render/terrain_doubles.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using testing::ConstantTerrain;
using testing::CraterTerrain;

constexpr double kRangeTol_m = 1e-3;  // the brief: exact to < 1 mm

/// First intersection of a ray with the ellipsoid (x^2+y^2)/A^2 + z^2/B^2 = 1.
double AnalyticEllipsoidRange(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double A,
                              double B) {
  const Eigen::Vector3d s(1.0 / A, 1.0 / A, 1.0 / B);
  const Eigen::Vector3d os = o.cwiseProduct(s), ds = d.cwiseProduct(s);
  const double qa = ds.squaredNorm(), qb = 2.0 * os.dot(ds), qc = os.squaredNorm() - 1.0;
  const double disc = qb * qb - 4.0 * qa * qc;
  if (disc < 0.0) return std::numeric_limits<double>::quiet_NaN();
  // Numerically stable smaller root.
  const double q = -0.5 * (qb - std::sqrt(disc));  // qb < 0 for a ray pointing at the body
  return qc / q;
}

/// A unit direction tilted by `tilt` from the local down at (lat, lon), towards azimuth az.
Eigen::Vector3d TiltedDown(double lat, double lon, double tilt, double az) {
  const Eigen::Matrix3d R_ML = Ellipsoid::Moon().CalcRotationEnu(lat, lon);
  const Eigen::Vector3d d_L(std::sin(tilt) * std::sin(az), std::sin(tilt) * std::cos(az),
                            -std::cos(tilt));
  return R_ML * d_L;
}

TEST(TerrainRayMarcher, FlatEllipsoidSlantRaysMatchAnalyticIntersection) {
  const ConstantTerrain terrain(0.0);
  const TerrainRayMarcher marcher(terrain);
  const Ellipsoid& e = Ellipsoid::Moon();
  int n = 0;
  for (double lat_deg : {0.0, 30.0, -62.0, 85.0}) {
    for (double alt : {15.0, 1500.0, 19300.0, 100000.0}) {
      for (double tilt_deg : {0.0, 10.0, 35.0, 60.0}) {
        for (double az_deg : {0.0, 120.0, 250.0}) {
          const double lat = lat_deg * kDegToRad, lon = 20.0 * kDegToRad;
          Ray ray;
          ray.origin_M = e.CalcCartesian({lat, lon, alt});
          ray.dir_M = TiltedDown(lat, lon, tilt_deg * kDegToRad, az_deg * kDegToRad);
          const double expected = AnalyticEllipsoidRange(ray.origin_M, ray.dir_M, e.a(), e.b());
          const RayHit hit = marcher.CastRay(ray);
          ASSERT_TRUE(hit.hit) << lat_deg << " " << alt << " " << tilt_deg;
          EXPECT_NEAR(hit.range_m, expected, kRangeTol_m)
              << "lat " << lat_deg << " alt " << alt << " tilt " << tilt_deg << " az " << az_deg;
          EXPECT_TRUE(testing::CompareMatrices(hit.p_MQ_M, ray.origin_M + expected * ray.dir_M,
                                               kRangeTol_m));
          // The normal of flat terrain is the ellipsoid normal.
          const Geodetic g = e.CalcGeodetic(hit.p_MQ_M);
          EXPECT_TRUE(
              testing::CompareMatrices(hit.normal_M, e.CalcNormal(g.lat_rad, g.lon_rad), 1e-9));
          ++n;
        }
      }
    }
  }
  EXPECT_EQ(n, 192);
}

TEST(TerrainRayMarcher, ConstantHeightTerrainMatchesClosedForms) {
  constexpr double kH = 750.0;
  const ConstantTerrain terrain(kH);
  const TerrainRayMarcher marcher(terrain);
  const Ellipsoid& e = Ellipsoid::Moon();
  // Along the ellipsoid normal the range is the altitude difference, exactly.
  for (double lat_deg : {0.0, 45.0, -80.0}) {
    const double lat = lat_deg * kDegToRad, lon = -1.2;
    Ray ray;
    ray.origin_M = e.CalcCartesian({lat, lon, 12345.0});
    ray.dir_M = -e.CalcNormal(lat, lon);
    const RayHit hit = marcher.CastRay(ray);
    ASSERT_TRUE(hit.hit);
    EXPECT_NEAR(hit.range_m, 12345.0 - kH, kRangeTol_m) << lat_deg;
  }
  // In the equatorial plane the surface at height H is the circle of radius a + H.
  const double rc = e.a() + kH;
  for (double alt : {1000.0, 8000.0, 50000.0}) {
    for (double tilt_deg : {5.0, 30.0, 55.0}) {
      const double t = tilt_deg * kDegToRad;
      Ray ray;
      ray.origin_M = Eigen::Vector3d(e.a() + alt, 0, 0);
      ray.dir_M = Eigen::Vector3d(-std::cos(t), std::sin(t), 0.0);
      const double b = ray.origin_M.dot(ray.dir_M);
      const double c = ray.origin_M.squaredNorm() - rc * rc;
      const double expected = -b - std::sqrt(b * b - c);
      const RayHit hit = marcher.CastRay(ray);
      ASSERT_TRUE(hit.hit);
      EXPECT_NEAR(hit.range_m, expected, kRangeTol_m) << "alt " << alt << " tilt " << tilt_deg;
    }
  }
}

/// An independent first crossing: dense uniform scan then bisection.
double BruteForceRange(const TerrainRayMarcher& m, const Ray& ray, double step) {
  auto f = [&](double s) { return m.CalcHeightAboveTerrain(ray.origin_M + s * ray.dir_M); };
  double a = 0.0;
  while (f(a + step) > 0.0) a += step;
  double b = a + step;
  for (int i = 0; i < 60; ++i) {
    const double c = 0.5 * (a + b);
    (f(c) > 0.0 ? a : b) = c;
  }
  return 0.5 * (a + b);
}

TEST(TerrainRayMarcher, CraterRaysMatchBruteForceAndAnalyticNormal) {
  const CraterTerrain crater(500.0, 100.0);
  const TerrainRayMarcher marcher(crater);
  const Ellipsoid& e = Ellipsoid::Moon();
  // Straight down at the centre: altitude plus depth.
  {
    Ray ray;
    ray.origin_M = e.CalcCartesian({0.0, 0.0, 800.0});
    ray.dir_M = -e.CalcNormal(0.0, 0.0);
    const RayHit hit = marcher.CastRay(ray);
    ASSERT_TRUE(hit.hit);
    EXPECT_NEAR(hit.range_m, 900.0, kRangeTol_m);
    EXPECT_TRUE(testing::CompareMatrices(hit.normal_M, e.CalcNormal(0.0, 0.0), 1e-9));
  }
  // Slant rays from above the rim into the bowl's walls.
  const double a = e.a();
  for (double tilt_deg : {20.0, 40.0, 60.0}) {
    for (double az_offset_deg : {-30.0, 0.0, 30.0}) {
      // Start 224 m from the centre, 300 m up, looking roughly towards the centre.
      const double lat0 = -200.0 / a, lon0 = 100.0 / a;
      const double az = std::atan2(-100.0, 200.0) + az_offset_deg * kDegToRad;
      Ray ray;
      ray.origin_M = e.CalcCartesian({lat0, lon0, 300.0});
      ray.dir_M = TiltedDown(lat0, lon0, tilt_deg * kDegToRad, az);
      const RayHit hit = marcher.CastRay(ray);
      ASSERT_TRUE(hit.hit);
      EXPECT_NEAR(hit.range_m, BruteForceRange(marcher, ray, 0.05), kRangeTol_m)
          << "tilt " << tilt_deg << " az offset " << az_offset_deg;
      // Normal from the paraboloid's gradient dh/dr = 2 depth r / R^2.
      const Geodetic g = e.CalcGeodetic(hit.p_MQ_M);
      const double east = a * g.lon_rad * std::cos(g.lat_rad), north = a * g.lat_rad;
      ASSERT_LT(std::hypot(east, north), crater.radius_m() - 5.0);  // inside the bowl
      const double k = 2.0 * crater.depth_m() / (crater.radius_m() * crater.radius_m());
      const Eigen::Vector3d n_L = Eigen::Vector3d(-k * east, -k * north, 1.0).normalized();
      const Eigen::Vector3d n_M = e.CalcRotationEnu(g.lat_rad, g.lon_rad) * n_L;
      EXPECT_TRUE(testing::CompareMatrices(hit.normal_M, n_M, 1e-4));
      EXPECT_LT(n_L.z(), 0.999);  // really on a wall
    }
  }
}

TEST(TerrainRayMarcher, MissesAreValues) {
  const ConstantTerrain flat(0.0);
  const TerrainRayMarcher marcher(flat);
  const Ellipsoid& e = Ellipsoid::Moon();
  const double lat = 0.3, lon = 0.4;
  const Eigen::Vector3d up = e.CalcNormal(lat, lon);
  const Eigen::Vector3d east = e.CalcRotationEnu(lat, lon).col(0);
  Ray ray;
  ray.origin_M = e.CalcCartesian({lat, lon, 1000.0});
  // Straight up.
  ray.dir_M = up;
  RayHit hit = marcher.CastRay(ray);
  EXPECT_FALSE(hit.hit);
  EXPECT_TRUE(std::isnan(hit.range_m));
  // Horizontal: a straight line never meets the convex surface below it.
  ray.dir_M = east;
  EXPECT_FALSE(marcher.CastRay(ray).hit);
  // Down, but the surface lies beyond max range.
  ray.dir_M = -up;
  ray.max_range_m = 999.0;
  EXPECT_FALSE(marcher.CastRay(ray).hit);
  ray.max_range_m = 1001.0;
  hit = marcher.CastRay(ray);
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range_m, 1000.0, kRangeTol_m);
  // Leaving the terrain's coverage (the crater terrain covers |lat|, |lon| < 0.1).
  const CraterTerrain crater(500.0, 100.0);
  const TerrainRayMarcher crater_marcher(crater);
  Ray out;
  out.origin_M = e.CalcCartesian({0.0, 0.099, 1000.0});
  out.dir_M = TiltedDown(0.0, 0.099, 89.0 * kDegToRad, kPi / 2);  // grazing, eastwards
  EXPECT_FALSE(crater_marcher.CastRay(out).hit);
}

TEST(TerrainRayMarcher, OriginBelowSurfaceHitsAtZeroRange) {
  const ConstantTerrain terrain(100.0);
  const TerrainRayMarcher marcher(terrain);
  Ray ray;
  ray.origin_M = Ellipsoid::Moon().CalcCartesian({0.1, 0.2, 50.0});
  ray.dir_M = -Ellipsoid::Moon().CalcNormal(0.1, 0.2);
  const RayHit hit = marcher.CastRay(ray);
  ASSERT_TRUE(hit.hit);
  EXPECT_EQ(hit.range_m, 0.0);
}

}  // namespace
}  // namespace trnsim

namespace trnsim {
namespace {

// Rough procedural terrain (craters, rocks, fBm at 1 m): slant and grazing rays
// find the same first crossing as a dense scan at a tenth of the resolution.
TEST(TerrainRayMarcher, ProceduralTerrainMatchesDenseScan) {
  ProceduralTerrainConfig c;
  c.site_lat_rad = 0.0;
  c.site_lon_rad = 0.0;
  c.size_east_m = c.size_north_m = 600.0;
  c.resolution_m = 1.0;
  c.seed = 11;
  c.rocks.k = 0.1;  // dense rocks: steep 1 m features
  const auto terrain = MakeProceduralTerrainSource(c);
  const TerrainRayMarcher marcher(*terrain);
  const Ellipsoid& e = Ellipsoid::Moon();
  const double a = e.a();
  int hits = 0;
  for (double tilt_deg : {0.0, 30.0, 60.0, 75.0, 82.0, 86.0}) {
    for (double az_deg : {0.0, 45.0, 100.0, 190.0, 280.0}) {
      // Start 40 m up, 150 m west of the centre, looking across the patch.
      const double lat0 = 0.0, lon0 = -150.0 / a;
      const double h0 = terrain->CalcHeight(lat0, lon0) + 40.0;
      Ray ray;
      ray.origin_M = e.CalcCartesian({lat0, lon0, h0});
      ray.dir_M = TiltedDown(lat0, lon0, tilt_deg * kDegToRad, az_deg * kDegToRad);
      ray.max_range_m = 350.0;  // stay inside the 600 m patch
      const RayHit hit = marcher.CastRay(ray);
      // Dense scan to max range.
      auto f = [&](double s) {
        return marcher.CalcHeightAboveTerrain(ray.origin_M + s * ray.dir_M);
      };
      // Leaving the patch (NaN heights) is a miss, as for the marcher.
      double s = 0.0;
      const double step = 0.1;
      double f_next = f(step);
      while (s + step <= ray.max_range_m && f_next > 0.0) {
        s += step;
        f_next = f(s + step);
      }
      const bool scan_hit = s + step <= ray.max_range_m && f_next <= 0.0;
      ASSERT_EQ(hit.hit, scan_hit) << "tilt " << tilt_deg << " az " << az_deg;
      if (!scan_hit) continue;
      double lo = s, hi = s + step;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (f(mid) > 0.0 ? lo : hi) = mid;
      }
      EXPECT_NEAR(hit.range_m, hi, kRangeTol_m) << "tilt " << tilt_deg << " az " << az_deg;
      ++hits;
    }
  }
  EXPECT_GE(hits, 18);
}

}  // namespace
}  // namespace trnsim
