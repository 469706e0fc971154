// Procedural terrain: crater statistics, the lone-crater profile, degradation,
// rocks, fBm, determinism, config errors and the TerrainSource properties.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/config.h"
#include "core/errors.h"
#include "env/procedural.h"
#include "tests/env/terrain_properties.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

ProceduralTerrainConfig Bare(double size_m, double res_m) {
  ProceduralTerrainConfig c;
  c.size_east_m = size_m;
  c.size_north_m = size_m;
  c.resolution_m = res_m;
  c.craters.enabled = false;
  c.rocks.enabled = false;
  c.roughness.enabled = false;
  return c;
}

bool Inside(double x, double y, const ProceduralTerrainConfig& c) {
  return std::abs(x) <= 0.5 * c.size_east_m && std::abs(y) <= 0.5 * c.size_north_m;
}

TEST(TerrainProcedural, CraterCountsFollowTheSizeFrequencyDistribution) {
  ProceduralTerrainConfig c = Bare(2000.0, 4.0);
  c.craters.enabled = true;
  c.craters.d_min_m = 8.0;
  c.craters.d_max_m = 400.0;
  c.seed = 7;
  const ProceduralTerrain t = GenerateProceduralTerrain(c);
  const double area = c.size_east_m * c.size_north_m;
  for (double thr : {10.0, 20.0, 50.0, 100.0, 200.0}) {
    int n = 0;
    for (const Crater& cr : t.craters) {
      if (cr.diameter_m > thr && Inside(cr.x_m, cr.y_m, c)) ++n;
    }
    // Trask: N(>D) = 10^-1.1 D^-2, truncated at d_max.
    const double expected = std::pow(10.0, -1.1) * (std::pow(thr, -2) - std::pow(400.0, -2)) * area;
    EXPECT_NEAR(n, expected, 3.0 * std::sqrt(expected) + 1.0) << "D > " << thr << " m";
  }
  // And the smallest bin is populated at its Poisson rate too.
  int n_small = 0;
  for (const Crater& cr : t.craters) {
    if (cr.diameter_m < 10.0 && Inside(cr.x_m, cr.y_m, c)) ++n_small;
  }
  const double e_small = CalcExpectedCraterDensity(c.craters, 8.0, 10.0) * area;
  EXPECT_NEAR(n_small, e_small, 3.0 * std::sqrt(e_small));
}

TEST(TerrainProcedural, DepthRatioFollowsTheSmallCraterTrend) {
  EXPECT_DOUBLE_EQ(CalcCraterDepthRatio(20.0), 0.1);
  EXPECT_NEAR(CalcCraterDepthRatio(1000.0), 0.196 * std::pow(1000.0, 0.01), 1e-12);
  EXPECT_NEAR(CalcCraterDepthRatio(400.0), 0.208, 1e-3);  // REFERENCE.md: ~0.21 for D >= 400 m
  EXPECT_NEAR(CalcCraterDepth(1000.0), 0.196 * std::pow(1000.0, 1.01), 1e-9);
  EXPECT_NEAR(CalcCraterRimHeight(1000.0), 0.036 * std::pow(1000.0, 1.01), 1e-9);
  EXPECT_LT(CalcCraterDepthRatio(100.0), CalcCraterDepthRatio(200.0));
}

TEST(TerrainProcedural, LoneFreshCraterHasItsDepthAndRimHeight) {
  constexpr double kD = 200.0, kRes = 1.0;
  ProceduralTerrainConfig c = Bare(600.0, kRes);
  c.craters.enabled = true;
  c.craters.sfd_k = 0.0;
  c.craters.list.push_back({0.0, 0.0, kD, 0.0});
  const ProceduralTerrain t = GenerateProceduralTerrain(c);
  ASSERT_EQ(t.craters.size(), 1u);
  // Expected from REFERENCE.md directly: d/D between 0.1 (40 m) and 0.196*400^0.01 (400 m),
  // log-linear; rim = 0.036/0.196 of the depth.
  const double ratio = 0.1 + std::log10(kD / 40.0) * (0.196 * std::pow(400.0, 0.01) - 0.1);
  const double depth = ratio * kD;           // 35.1 m, rim crest to floor
  const double rim = depth * 0.036 / 0.196;  // 6.45 m above the surroundings
  float lo = 1e9f, hi = -1e9f;
  double r_hi = 0;
  const GeoRaster& ras = t.raster;
  for (int r = 0; r < ras.rows(); ++r) {
    for (int col = 0; col < ras.cols(); ++col) {
      const float h = ras.at(r, col);
      const double x = t.x0_m + col * kRes, y = t.y0_m - r * kRes;
      lo = std::min(lo, h);
      if (h > hi) {
        hi = h;
        r_hi = std::hypot(x, y);
      }
      if (std::hypot(x, y) > 1.5 * 0.5 * kD + kRes) {
        EXPECT_EQ(h, 0.0f);  // flat surroundings
      }
    }
  }
  // Grid tolerance: the steepest wall slope (~0.4) times half a cell.
  const double tol = 0.4 * 0.5 * kRes * std::sqrt(2.0);
  EXPECT_NEAR(hi, rim, tol);
  EXPECT_NEAR(hi - lo, depth, tol);
  EXPECT_NEAR(r_hi, 0.5 * kD, 1.5 * kRes);  // the rim crest is at r = R
  EXPECT_NEAR(t.craters[0].depth_m, depth, 1e-9);
  EXPECT_NEAR(t.craters[0].rim_height_m, rim, 1e-9);
  // Fassett-Thomson shape: half-way up the wall at r = 0.5.
  const double h_half = CalcCraterProfile(t.craters[0], 0.5);
  const double p = [](double r) {
    return -0.22881 + 0.22753 * r + 0.08312 * r * r - 0.03950 * r * r * r;
  }(0.5);
  const double p0 = -0.22881, p1 = -0.22881 + 0.22753 + 0.08312 - 0.03950;
  EXPECT_NEAR(h_half, rim + depth * (p - p1) / (p1 - p0), 1e-9);
}

TEST(TerrainProcedural, DegradationReducesDepthAndRim) {
  Crater fresh{0, 0, 100.0, CalcCraterDepth(100.0), CalcCraterRimHeight(100.0), 0.0};
  double prev_depth = 1e9, prev_rim = 1e9;
  for (double tau : {0.0, 0.02, 0.05, 0.1, 0.2, 0.4}) {
    Crater c = fresh;
    c.tau = tau;
    double rim = -1e9;
    for (double r = 0.5; r < 3.0; r += 0.005) rim = std::max(rim, CalcCraterProfile(c, r));
    const double depth = rim - CalcCraterProfile(c, 0.0);
    EXPECT_LT(depth, prev_depth) << tau;
    EXPECT_LT(rim, prev_rim + 1e-12) << tau;
    prev_depth = depth;
    prev_rim = rim;
  }
  // A heavily degraded crater keeps less than half its fresh depth.
  Crater old = fresh;
  old.tau = 0.2;
  EXPECT_LT(CalcCraterProfile(old, 1.0) - CalcCraterProfile(old, 0.0), 0.5 * fresh.depth_m);
}

TEST(TerrainProcedural, RockAreaFractionFollowsGolombekRapp) {
  // k = 0.1: F(0.3 m) = 0.1 exp(-3.31 * 0.3) = 3.7 % of the area in rocks >= 0.3 m.
  ProceduralTerrainConfig c = Bare(100.0, 0.1);
  c.rocks.enabled = true;
  c.rocks.k = 0.1;
  c.rocks.d_min_m = 0.2;
  c.rocks.d_max_m = 4.0;
  c.seed = 11;
  const ProceduralTerrain t = GenerateProceduralTerrain(c);
  const double area = c.size_east_m * c.size_north_m;
  const double q = CalcRockQ(0.1);
  EXPECT_NEAR(q, 3.31, 1e-12);
  double a03 = 0, a_all = 0;
  for (const Rock& r : t.rocks) {
    if (!Inside(r.x_m, r.y_m, c)) continue;
    const double a = kPi * r.diameter_m * r.diameter_m / 4;
    a_all += a;
    if (r.diameter_m >= 0.3) a03 += a;
  }
  const double f03 = 0.1 * (std::exp(-q * 0.3) - std::exp(-q * 4.0));
  EXPECT_NEAR(f03, 0.0370, 0.0005);
  // Poisson sampling error of the summed area: var = A * int a(D)^2 n(D) dD = A * int pi D^2/4 k q
  // e^{-qD} dD.
  double var = 0;
  for (double D = 0.3; D < 4.0; D += 1e-4)
    var += kPi * D * D / 4 * 0.1 * q * std::exp(-q * D) * 1e-4;
  const double sigma = std::sqrt(var / area);
  EXPECT_NEAR(a03 / area, f03, 3 * sigma);
  EXPECT_LT(3 * sigma, 0.01);  // the check is meaningful (sigma well below the 3.7 %)
  // Rocks in the raster: for a Boolean model the covered fraction is 1 - exp(-F).
  const double f_all = CalcExpectedRockAreaFraction(0.1, 0.2, 4.0);
  int covered = 0;
  for (float h : t.raster.data()) covered += h > 0.0f ? 1 : 0;
  const double covered_frac = static_cast<double>(covered) / t.raster.data().size();
  EXPECT_NEAR(covered_frac, 1 - std::exp(-f_all), 0.1 * f_all);
  // Rock heights: hemispheroids of height 0.5 D.
  float hmax = 0;
  double dmax = 0;
  for (const Rock& r : t.rocks) dmax = std::max(dmax, r.diameter_m);
  for (float h : t.raster.data()) hmax = std::max(hmax, h);
  EXPECT_LE(hmax, 0.5 * dmax + 1e-6);
  EXPECT_GT(hmax, 0.5 * dmax - 0.5 * dmax * 0.2);
}

double Rms(const std::vector<float>& v) {
  double s = 0, s2 = 0;
  for (float x : v) {
    s += x;
    s2 += static_cast<double>(x) * x;
  }
  const double m = s / v.size();
  return std::sqrt(s2 / v.size() - m * m);
}

TEST(TerrainProcedural, FbmHasItsRmsAndHurstExponent) {
  ProceduralTerrainConfig c = Bare(1000.0, 1.0);
  c.roughness.enabled = true;
  c.roughness.rms_m = 0.5;
  c.roughness.hurst = 0.8;
  c.roughness.reference_scale_m = 50.0;
  c.seed = 3;
  const ProceduralTerrain t = GenerateProceduralTerrain(c);
  EXPECT_NEAR(Rms(t.raster.data()), 0.5, 0.05);
  // RMS height difference at lags well inside [2 m, 50 m] grows as lag^H.
  auto sf = [&](int lag) {
    double s2 = 0;
    int n = 0;
    for (int r = 0; r < t.raster.rows(); r += 2) {
      for (int col = 0; col + lag < t.raster.cols(); col += 2) {
        const double d = t.raster.at(r, col + lag) - t.raster.at(r, col);
        s2 += d * d;
        ++n;
      }
    }
    return std::sqrt(s2 / n);
  };
  const double slope = std::log2(sf(8) / sf(4));
  EXPECT_NEAR(slope, 0.8, 0.2);
}

TEST(TerrainProcedural, SameSeedGivesIdenticalBytes) {
  ProceduralTerrainConfig c;
  c.size_east_m = 300;
  c.size_north_m = 200;
  c.resolution_m = 0.5;
  c.seed = 99;
  const ProceduralTerrain a = GenerateProceduralTerrain(c);
  const ProceduralTerrain b = GenerateProceduralTerrain(c);
  ASSERT_EQ(a.raster.data().size(), b.raster.data().size());
  EXPECT_EQ(std::memcmp(a.raster.data().data(), b.raster.data().data(),
                        a.raster.data().size() * sizeof(float)),
            0);
  EXPECT_EQ(a.craters.size(), b.craters.size());
  EXPECT_GT(a.craters.size(), 10u);
  EXPECT_GT(a.rocks.size(), 0u);
  c.seed = 100;
  const ProceduralTerrain d = GenerateProceduralTerrain(c);
  EXPECT_NE(std::memcmp(a.raster.data().data(), d.raster.data().data(),
                        a.raster.data().size() * sizeof(float)),
            0);
}

TEST(TerrainProcedural, GridGeometryAndProperties) {
  ProceduralTerrainConfig c;
  c.site_lat_rad = 20 * kDegToRad;
  c.site_lon_rad = -170 * kDegToRad;
  c.size_east_m = 400;
  c.size_north_m = 300;
  c.resolution_m = 2;
  auto src = MakeProceduralTerrainSource(c, Interpolation::kBicubic);
  const GeoGrid& g = src->raster().grid();
  EXPECT_EQ(g.cols, 200);
  EXPECT_EQ(g.rows, 150);
  // Cells are 2 m at the site on the ellipsoid.
  const Ellipsoid& e = Ellipsoid::Moon();
  const Eigen::Vector3d p0 = e.CalcCartesian({g.lat_of_row(75), g.lon_of_col(100), 0});
  const Eigen::Vector3d p1 = e.CalcCartesian({g.lat_of_row(75), g.lon_of_col(101), 0});
  const Eigen::Vector3d p2 = e.CalcCartesian({g.lat_of_row(76), g.lon_of_col(100), 0});
  EXPECT_NEAR((p1 - p0).norm(), 2.0, 1e-4);
  EXPECT_NEAR((p2 - p0).norm(), 2.0, 1e-4);
  EXPECT_TRUE(src->Covers(c.site_lat_rad, c.site_lon_rad));
  EXPECT_FALSE(src->Covers(c.site_lat_rad + 0.01, c.site_lon_rad));
  EXPECT_NE(src->ellipsoidal_raster(), nullptr);
  EXPECT_TRUE(testing::CheckTerrainProperties(*src, 300));
}

TEST(TerrainProcedural, RegionAcrossTheAntimeridian) {
  ProceduralTerrainConfig c;
  c.site_lat_rad = -30 * kDegToRad;
  c.site_lon_rad = 180 * kDegToRad;
  c.size_east_m = 2000;
  c.size_north_m = 1000;
  c.resolution_m = 4;
  auto src = MakeProceduralTerrainSource(c);
  const GeoBox b = src->bounds();
  EXPECT_GT(b.lon_min_rad, b.lon_max_rad);  // the box wraps
  EXPECT_TRUE(src->Covers(c.site_lat_rad, kPi));
  EXPECT_TRUE(src->Covers(c.site_lat_rad, -kPi));
  EXPECT_TRUE(src->Covers(c.site_lat_rad, -179.99 * kDegToRad));
  EXPECT_TRUE(src->Covers(c.site_lat_rad, 179.99 * kDegToRad));
  EXPECT_FALSE(src->Covers(c.site_lat_rad, -179.9 * kDegToRad));
  EXPECT_EQ(src->CalcHeight(c.site_lat_rad, kPi), src->CalcHeight(c.site_lat_rad, -kPi));
  EXPECT_TRUE(testing::CheckTerrainProperties(*src, 300));
}

constexpr const char* kYaml = R"(site_lat_deg: 1.0
site_lon_deg: 2.0
size_m: [500, 400]
resolution_m: 2.0
seed: 5
craters:
  d_max_m: 100
  degradation: {model: age, kappa_t_m2: 100}
  list:
    - {x_m: 10, y_m: -5, diameter_m: 50}
rocks: {k: 0.02, shape: cone}
roughness: {hurst: 0.7, rms_m: 0.2}
)";

TEST(TerrainProcedural, YamlLoads) {
  const auto cfg = LoadProceduralTerrainConfig(ConfigNode::LoadString(kYaml, "site.yaml"));
  EXPECT_NEAR(cfg.site_lat_rad, 1.0 * kDegToRad, 1e-15);
  EXPECT_EQ(cfg.size_east_m, 500);
  EXPECT_EQ(cfg.size_north_m, 400);
  EXPECT_EQ(cfg.seed, 5u);
  EXPECT_EQ(cfg.craters.degradation, DegradationModel::kAge);
  EXPECT_EQ(cfg.craters.kappa_t_m2, 100);
  ASSERT_EQ(cfg.craters.list.size(), 1u);
  EXPECT_EQ(cfg.craters.list[0].diameter_m, 50);
  EXPECT_EQ(cfg.rocks.shape, RockShape::kCone);
  EXPECT_EQ(cfg.roughness.hurst, 0.7);
  const ProceduralTerrain t = GenerateProceduralTerrain(cfg);
  EXPECT_EQ(t.raster.cols(), 250);
}

TEST(TerrainProcedural, ShippedSiteConfigLoads) {
  const auto cfg =
      LoadProceduralTerrainConfigFile(testing::SourceDir() / "data/terrain/procedural_site.yaml");
  EXPECT_EQ(cfg.size_east_m, 2000.0);
  EXPECT_EQ(cfg.resolution_m, 1.0);
  EXPECT_EQ(cfg.site_lat_rad, 0.0);
}

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadProceduralTerrainConfig(ConfigNode::LoadString(yaml, "bad.yaml"));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(TerrainProcedural, ConfigErrorsNameFileLineAndKey) {
  // Unknown key, nested.
  std::string m = ErrorOf("resolution_m: 1\ncraters:\n  d_mim_m: 3\n");
  EXPECT_NE(m.find("bad.yaml:3"), std::string::npos) << m;
  EXPECT_NE(m.find("craters.d_mim_m"), std::string::npos) << m;
  // Wrong type.
  m = ErrorOf("size_m: [100, 100]\nresolution_m: fine\n");
  EXPECT_NE(m.find("bad.yaml:2"), std::string::npos) << m;
  EXPECT_NE(m.find("resolution_m"), std::string::npos) << m;
  // Out of range.
  m = ErrorOf("roughness:\n  hurst: 1.5\n");
  EXPECT_NE(m.find("bad.yaml:2"), std::string::npos) << m;
  EXPECT_NE(m.find("roughness.hurst"), std::string::npos) << m;
  m = ErrorOf("site_lat_deg: 89\n");
  EXPECT_NE(m.find("site_lat_deg"), std::string::npos) << m;
  m = ErrorOf("craters:\n  degradation: {model: ancient}\n");
  EXPECT_NE(m.find("craters.degradation.model"), std::string::npos) << m;
  // Missing file.
  try {
    LoadProceduralTerrainConfigFile("/nonexistent/terrain.yaml");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/terrain.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace trnsim
