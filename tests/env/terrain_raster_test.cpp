// GeoRaster interpolation, longitude wrap, poles, and the RasterTerrain
// reference-surface conversion.
#include <gtest/gtest.h>

#include <cmath>

#include "env/geo_raster.h"
#include "tests/env/terrain_properties.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

constexpr double kExact_m = 1e-6;  // float storage of values of order 10 m
constexpr double kDeg = kDegToRad;

// A regional grid with posts every 0.01 deg from (lat 10, lon 20) north-down.
GeoGrid SmallGrid(int rows = 21, int cols = 31) {
  GeoGrid g;
  g.rows = rows;
  g.cols = cols;
  g.lat0_rad = 10.2 * kDeg;
  g.dlat_rad = -0.01 * kDeg;
  g.lon0_rad = 20.0 * kDeg;
  g.dlon_rad = 0.01 * kDeg;
  return g;
}

// Fills with f(v, u) of the continuous grid coordinates (row v, column u).
template <typename F>
GeoRaster Fill(const GeoGrid& g, F f) {
  GeoRaster r(g);
  for (int i = 0; i < g.rows; ++i) {
    for (int j = 0; j < g.cols; ++j) r.at(i, j) = static_cast<float>(f(i, j));
  }
  r.Update();
  return r;
}

TEST(TerrainRaster, BilinearExactOnBilinearFunctions) {
  const GeoGrid g = SmallGrid();
  auto f = [](double v, double u) { return 3.0 + 0.5 * v - 0.25 * u + 0.125 * u * v; };
  const GeoRaster r = Fill(g, f);
  double worst = 0;
  for (double v = 0.0; v <= g.rows - 1; v += 0.37) {
    for (double u = 0.0; u <= g.cols - 1; u += 0.41) {
      const double h = r.Sample(g.lat_of_row(v), g.lon_of_col(u), Interpolation::kBilinear);
      worst = std::max(worst, std::abs(h - f(v, u)));
    }
  }
  EXPECT_LT(worst, kExact_m * 10);
}

TEST(TerrainRaster, BicubicExactOnQuadratics) {
  const GeoGrid g = SmallGrid();
  auto f = [](double v, double u) {
    return 1.0 + 0.3 * v - 0.2 * u + 0.02 * v * v - 0.015 * u * u + 0.01 * u * v;
  };
  const GeoRaster r = Fill(g, f);
  double worst = 0;
  // Away from the clamped edge rows/cols, Keys' cubic reproduces quadratics.
  for (double v = 1.0; v <= g.rows - 2; v += 0.37) {
    for (double u = 1.0; u <= g.cols - 2; u += 0.41) {
      const double h = r.Sample(g.lat_of_row(v), g.lon_of_col(u), Interpolation::kBicubic);
      worst = std::max(worst, std::abs(h - f(v, u)));
    }
  }
  EXPECT_LT(worst, kExact_m * 20);
  // Bilinear is not exact on the quadratic between posts: the test would catch a swap.
  const double v = 5.5, u = 7.5;
  const double hb = r.Sample(g.lat_of_row(v), g.lon_of_col(u), Interpolation::kBilinear);
  EXPECT_GT(std::abs(hb - f(v, u)), 1e-3);
}

TEST(TerrainRaster, OutsideAndHolesAreNaN) {
  const GeoGrid g = SmallGrid();
  GeoRaster r = Fill(g, [](double, double) { return 5.0; });
  EXPECT_TRUE(std::isnan(r.Sample(g.lat_of_row(-0.5), g.lon_of_col(3), Interpolation::kBilinear)));
  EXPECT_TRUE(
      std::isnan(r.Sample(g.lat_of_row(3), g.lon_of_col(g.cols - 0.5), Interpolation::kBilinear)));
  EXPECT_FALSE(r.Covers(g.lat_of_row(3), g.lon_of_col(-0.01)));
  EXPECT_TRUE(r.Covers(g.lat_of_row(g.rows - 1), g.lon_of_col(g.cols - 1)));
  r.at(10, 10) = std::numeric_limits<float>::quiet_NaN();
  r.Update();
  EXPECT_EQ(r.CountNoData(), 1);
  EXPECT_TRUE(
      std::isnan(r.Sample(g.lat_of_row(10.3), g.lon_of_col(9.6), Interpolation::kBilinear)));
  EXPECT_TRUE(std::isnan(r.Sample(g.lat_of_row(10.3), g.lon_of_col(9.6), Interpolation::kBicubic)));
  // Two cells away only the bicubic outer ring sees the hole: falls back to bilinear.
  EXPECT_NEAR(r.Sample(g.lat_of_row(11.5), g.lon_of_col(11.5), Interpolation::kBicubic), 5.0,
              kExact_m);
}

GeoGrid GlobalGrid() {  // like LDEM_4 at 1 deg: rows at 89.5..-89.5, cols at 0.5..359.5
  GeoGrid g;
  g.rows = 180;
  g.cols = 360;
  g.lat0_rad = 89.5 * kDeg;
  g.dlat_rad = -1.0 * kDeg;
  g.lon0_rad = 0.5 * kDeg;
  g.dlon_rad = 1.0 * kDeg;
  return g;
}

TEST(TerrainRaster, LongitudeWrapsForGlobalRasters) {
  const GeoGrid g = GlobalGrid();
  auto f = [&](double v, double u) {
    return 100.0 * std::cos(g.lon_of_col(u)) + 10.0 * std::sin(2 * g.lat_of_row(v));
  };
  const GeoRaster r = Fill(g, f);
  ASSERT_TRUE(r.wraps_longitude());
  // Across the seam between column 359 (359.5 deg) and column 0 (0.5 deg).
  const double lat = 12.5 * kDeg;
  const double h_seam = r.Sample(lat, 0.0, Interpolation::kBilinear);
  const double expected = 0.5 * (f(77, 359) + f(77, 0));
  EXPECT_NEAR(h_seam, expected, 1e-4);
  for (Interpolation in : {Interpolation::kBilinear, Interpolation::kBicubic}) {
    EXPECT_NEAR(r.Sample(lat, 0.2 * kDeg, in), r.Sample(lat, 360.2 * kDeg, in), 1e-9);
    EXPECT_NEAR(r.Sample(lat, -0.2 * kDeg, in), r.Sample(lat, 359.8 * kDeg, in), 1e-9);
    // Continuity: a step of 1e-6 deg across the seam changes the height by < 1 mm.
    EXPECT_NEAR(r.Sample(lat, -1e-8, in), r.Sample(lat, 1e-8, in), 1e-3);
  }
}

TEST(TerrainRaster, PolesAreFiniteAndSingleValued) {
  const GeoGrid g = GlobalGrid();
  const GeoRaster r = Fill(g, [&](double v, double u) {
    return 50.0 * std::cos(g.lon_of_col(u)) * std::cos(g.lat_of_row(v)) + v;
  });
  ASSERT_TRUE(r.reaches_north_pole());
  ASSERT_TRUE(r.reaches_south_pole());
  EXPECT_TRUE(r.bounds().global);
  for (Interpolation in : {Interpolation::kBilinear, Interpolation::kBicubic}) {
    const double n0 = r.Sample(kPi / 2, 0.0, in);
    ASSERT_TRUE(std::isfinite(n0));
    for (double lon : {-170.0, -90.0, 33.0, 180.0}) {
      EXPECT_NEAR(r.Sample(kPi / 2, lon * kDeg, in), n0, 1e-9);  // one value at the pole
      EXPECT_TRUE(std::isfinite(r.Sample(-kPi / 2, lon * kDeg, in)));
      EXPECT_TRUE(std::isfinite(r.Sample(89.9 * kDeg, lon * kDeg, in)));
      EXPECT_TRUE(std::isfinite(r.Sample(90.3 * kDeg, lon * kDeg, in)));  // reflected
    }
    // The pole value is the mean of the first row.
    double mean = 0;
    for (int c = 0; c < g.cols; ++c) mean += r.at(0, c);
    EXPECT_NEAR(n0, mean / g.cols, 1e-6);
    // Continuous towards the pole.
    EXPECT_NEAR(r.Sample(89.9999 * kDeg, 40 * kDeg, in), n0, 0.01);
  }
}

TEST(TerrainRaster, SphereReferenceConvertsToEllipsoidHeight) {
  // A constant height of 100 m above the 1737.4 km sphere.
  const GeoGrid g = GlobalGrid();
  GeoRaster r = Fill(g, [](double, double) { return 100.0; });
  const RasterTerrain t(std::move(r), ReferenceSurface::Sphere(1737400.0), Interpolation::kBilinear,
                        "sphere test");
  const Ellipsoid& e = Ellipsoid::Moon();
  for (double lat_deg : {0.0, 30.0, 45.0, 60.0, 89.0, 90.0, -90.0}) {
    const double lat = lat_deg * kDeg;
    const double h = t.CalcHeight(lat, 0.3);
    // Closed form: the sphere of radius 1737500 along the ellipsoid normal.
    const Eigen::Vector3d C = e.CalcCartesian({lat, 0.3, 0.0});
    const Eigen::Vector3d n = e.CalcNormal(lat, 0.3);
    const double cn = C.dot(n);
    const double H = -cn + std::sqrt(cn * cn - C.squaredNorm() + 1737500.0 * 1737500.0);
    EXPECT_NEAR(h, H, 1e-6) << lat_deg;
  }
  EXPECT_NEAR(t.CalcHeight(0.0, 0.0), 100.0 - 1140.0, 1e-6);     // a - R = 1140 m at the equator
  EXPECT_NEAR(t.CalcHeight(kPi / 2, 0.0), 100.0 - 600.0, 1e-6);  // b - R = 600 m at the pole
  EXPECT_EQ(t.ellipsoidal_raster(), nullptr);
}

TEST(TerrainRaster, PropertiesOfRasterTerrain) {
  const GeoGrid g = GlobalGrid();
  GeoRaster r = Fill(g, [&](double v, double u) {
    return 2000.0 * std::sin(3 * g.lon_of_col(u)) * std::cos(g.lat_of_row(v)) + 30.0 * v;
  });
  const RasterTerrain sphere(r, ReferenceSurface::Sphere(1737400.0), Interpolation::kBicubic, "s");
  const RasterTerrain none(r, ReferenceSurface::None(), Interpolation::kBilinear, "n");
  EXPECT_TRUE(testing::CheckTerrainProperties(sphere, 200));
  EXPECT_TRUE(testing::CheckTerrainProperties(none, 200));
  const GeoRaster loc = Fill(SmallGrid(), [](double v, double u) { return 0.3 * v * u; });
  const RasterTerrain local(loc, ReferenceSurface::None(), Interpolation::kBicubic, "local");
  EXPECT_TRUE(testing::CheckTerrainProperties(local, 200));
}

}  // namespace
}  // namespace trnsim
