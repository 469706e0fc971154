// Tests of the hazard detection and avoidance (hda/hda.h) on synthetic point
// clouds of known terrain: a tilted plane, a lone rock, a crater wall, range
// noise with dropouts and outliers, an all-hazard field and holes.

#include "hda/hda.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "core/errors.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using Terrain = std::function<double(double e, double n)>;

// Tolerances.
constexpr double kSlopeTolDeg = 0.1;
constexpr double kRockTol_m = 0.03;

struct Sampling {
  double half_size_m = 15.0;
  double spacing_m = 0.06;
  double noise_sigma_m = 0.0;
  double dropout = 0.0;
  uint64_t seed = 1;
  // Points are skipped where this returns true (holes).
  std::function<bool(double, double)> hole = [](double, double) { return false; };
};

// Points on a jittered square lattice over the terrain.
std::vector<Eigen::Vector3f> MakePoints(const Terrain& z, const Sampling& s) {
  std::mt19937_64 rng(s.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Vector3f> pts;
  const int n = static_cast<int>(2.0 * s.half_size_m / s.spacing_m);
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const double e = -s.half_size_m + (j + 0.5 * (u(rng) - 0.5)) * s.spacing_m;
      const double nn = -s.half_size_m + (i + 0.5 * (u(rng) - 0.5)) * s.spacing_m;
      const double noise = s.noise_sigma_m * g(rng);
      if (u(rng) < s.dropout || s.hole(e, nn)) continue;
      pts.emplace_back(e, nn, z(e, nn) + noise);
    }
  }
  return pts;
}

HdaConfig RoboticConfig() {
  HdaConfig c;
  c.vehicle.footprint_diameter_m = 4.0;
  c.max_region_size_m = 40.0;
  return c;
}

// A hemispherical rock of radius r on z = base(e, n).
Terrain WithRock(Terrain base, Eigen::Vector2d at, double r) {
  return [=](double e, double n) {
    const double d2 = (e - at.x()) * (e - at.x()) + (n - at.y()) * (n - at.y());
    return base(e, n) + (d2 < r * r ? std::sqrt(r * r - d2) : 0.0);
  };
}

// Whether the window of the footprint around cell (i, j) lies inside the grid.
bool Interior(const ElevationGrid& g, int i, int j, double diameter_m) {
  const int h = static_cast<int>(std::lround(0.5 * diameter_m / g.resolution_m));
  return i >= h && j >= h && i + h < g.rows && j + h < g.cols;
}

TEST(Hda, TiltedPlaneSlopeIsExact) {
  const double slope_deg = 7.0;
  const double t = std::tan(slope_deg * kDegToRad);
  const Terrain plane = [t](double e, double n) { return 20.0 + t * (0.6 * e + 0.8 * n); };
  const HdaConfig c = RoboticConfig();
  const HdaResult r = CalcHazardMapFromPoints(MakePoints(plane, {}), c, {0, 0});
  ASSERT_TRUE(r.ok()) << r.BriefReport();
  const ElevationGrid& g = r.elevation;
  EXPECT_NEAR(g.resolution_m, 0.1, 1e-12);
  int checked = 0;
  for (int i = 0; i < g.rows; i += 7) {
    for (int j = 0; j < g.cols; j += 7) {
      if (!Interior(g, i, j, 4.0)) continue;
      ++checked;
      ASSERT_NEAR(r.slope_deg[g.index(i, j)], slope_deg, kSlopeTolDeg) << i << " " << j;
      EXPECT_EQ(r.hazard[g.index(i, j)], 0.0f);
    }
  }
  EXPECT_GT(checked, 500);
  EXPECT_NEAR(r.site.slope_rad * kRadToDeg, slope_deg, kSlopeTolDeg);
  EXPECT_LT(r.site.roughness_m, 0.02);
  // The target is safe: the site is the target's cell.
  EXPECT_LT(r.site_en_m.norm(), 0.11);
  EXPECT_NEAR(r.site.height_m, plane(r.site_en_m.x(), r.site_en_m.y()), 0.01);
}

TEST(Hda, LoneRockFoundInItsCellWithItsHeight) {
  const Eigen::Vector2d rock(5.0, -3.0);
  const double height = 0.5;
  const Terrain ground = WithRock([](double, double) { return -3.0; }, rock, height);
  const HdaConfig c = RoboticConfig();
  const HdaResult r = CalcHazardMapFromPoints(MakePoints(ground, {}), c, rock);
  const ElevationGrid& g = r.elevation;
  size_t best = 0;
  for (size_t k = 0; k < r.roughness_m.size(); ++k) {
    if (!std::isnan(r.roughness_m[k]) &&
        (std::isnan(r.roughness_m[best]) || r.roughness_m[k] > r.roughness_m[best]))
      best = k;
  }
  int ri = 0, rj = 0;
  ASSERT_TRUE(g.CellOf(rock.x(), rock.y(), &ri, &rj));
  EXPECT_EQ(best, g.index(ri, rj))
      << "roughest cell E " << g.e_of(best % g.cols) << " N " << g.n_of(best / g.cols);
  EXPECT_NEAR(r.roughness_m[g.index(ri, rj)], height, kRockTol_m);
  EXPECT_EQ(r.hazard[g.index(ri, rj)], 1.0f);
  // Off the rock the ground is safe.
  int fi = 0, fj = 0;
  ASSERT_TRUE(g.CellOf(rock.x() - 3.0, rock.y() + 3.0, &fi, &fj));
  EXPECT_EQ(r.hazard[g.index(fi, fj)], 0.0f);
  // The target is on the rock: the site moves just clear of it.
  ASSERT_TRUE(r.ok()) << r.BriefReport();
  const double d = (r.site_en_m - rock).norm();
  EXPECT_GT(d, 2.0 + 0.5);
  EXPECT_LT(d, 6.0);
  EXPECT_LT(r.site.roughness_m, 0.02);
}

TEST(Hda, CraterWallIsAHazardWithItsSlope) {
  // A paraboloid bowl of radius 10 m and depth 5 m at the origin: wall slope
  // atan(2 d r / R^2); the plane fit over a symmetric window of a quadratic
  // recovers the gradient at the centre.
  const double Rc = 10.0, depth = 5.0;
  const Terrain crater = [=](double e, double n) {
    const double r2 = e * e + n * n;
    return r2 < Rc * Rc ? depth * (r2 / (Rc * Rc) - 1.0) : 0.0;
  };
  HdaConfig c = RoboticConfig();
  Sampling s;
  s.half_size_m = 18.0;
  const HdaResult r = CalcHazardMapFromPoints(MakePoints(crater, s), c, {0, 0});
  const ElevationGrid& g = r.elevation;
  for (double rr : {3.0, 5.0, 7.0}) {
    int i = 0, j = 0;
    ASSERT_TRUE(g.CellOf(rr, 0.0, &i, &j));
    const double expected = std::atan(2.0 * depth * g.e_of(j) / (Rc * Rc)) * kRadToDeg;
    EXPECT_NEAR(r.slope_deg[g.index(i, j)], expected, 0.2) << "r = " << rr;
    EXPECT_EQ(r.hazard[g.index(i, j)], 1.0f) << "r = " << rr;
  }
  ASSERT_TRUE(r.ok()) << r.BriefReport();
  EXPECT_GT(r.site_en_m.norm(), Rc + 2.0) << "the site is on the crater's floor or wall";
  EXPECT_LT(r.site.slope_rad * kRadToDeg, 1.0);
}

TEST(Hda, RobustToRangeNoiseDropoutsAndOutliers) {
  const Eigen::Vector2d rock(-4.0, 2.0);
  const double t = std::tan(3.0 * kDegToRad);
  const Terrain ground = WithRock([t](double e, double) { return t * e; }, rock, 0.4);
  Sampling s;
  s.noise_sigma_m = 0.02;
  s.dropout = 0.2;
  s.seed = 7;
  std::vector<Eigen::Vector3f> pts = MakePoints(ground, s);
  // Spurious returns 5 m above the ground.
  const size_t clean = pts.size();
  for (int k = 0; k < 50; ++k) {
    const double e = -10.0 + 0.4 * k, n = 8.0 - 0.3 * k;
    pts.emplace_back(e, n, ground(e, n) + 5.0);
  }
  const HdaConfig c = RoboticConfig();
  const HdaResult r = CalcHazardMapFromPoints(pts, c, rock);
  EXPECT_LE(r.points_filtered, static_cast<int64_t>(clean));
  const ElevationGrid& g = r.elevation;
  int ri = 0, rj = 0;
  ASSERT_TRUE(g.CellOf(rock.x(), rock.y(), &ri, &rj));
  EXPECT_NEAR(r.roughness_m[g.index(ri, rj)], 0.4, 0.06);
  EXPECT_EQ(r.hazard[g.index(ri, rj)], 1.0f);
  // Far from the rock: the slope is right and almost nothing is a hazard.
  int far = 0, far_hazard = 0, no_data = 0;
  double slope_sum = 0.0;
  for (int i = 0; i < g.rows; ++i) {
    for (int j = 0; j < g.cols; ++j) {
      if (!Interior(g, i, j, 4.0)) continue;
      if (std::hypot(g.e_of(j) - rock.x(), g.n_of(i) - rock.y()) < 3.0) continue;
      const float h = r.hazard[g.index(i, j)];
      if (std::isnan(h)) {
        ++no_data;
        continue;
      }
      ++far;
      far_hazard += h > 0.5f ? 1 : 0;
      slope_sum += r.slope_deg[g.index(i, j)];
    }
  }
  ASSERT_GT(far, 10000);
  EXPECT_LT(static_cast<double>(no_data) / far, 0.01);
  EXPECT_LT(static_cast<double>(far_hazard) / far, 0.001);
  EXPECT_NEAR(slope_sum / far, 3.0, 0.1);
  ASSERT_TRUE(r.ok()) << r.BriefReport();
  EXPECT_GT((r.site_en_m - rock).norm(), 2.4);
}

TEST(Hda, OutlierFiltersDropSpikesWithEitherSearch) {
  const Terrain flat = [](double e, double n) { return 0.01 * e - 0.02 * n; };
  Sampling s;
  s.half_size_m = 5.0;
  s.noise_sigma_m = 0.01;
  std::vector<Eigen::Vector3f> pts = MakePoints(flat, s);
  const size_t clean = pts.size();
  for (int k = 0; k < 20; ++k) pts.emplace_back(-4.0 + 0.4 * k, 1.0, 3.0);
  for (OutlierMethod m : {OutlierMethod::kGrid, OutlierMethod::kPcl}) {
    HdaConfig c = RoboticConfig();
    c.voxel_leaf_m = 0.0;
    c.outlier_method = m;
    const std::vector<Eigen::Vector3f> kept = FilterPoints(pts, c);
    int spikes = 0;
    for (const Eigen::Vector3f& p : kept) spikes += p.z() > 1.0f ? 1 : 0;
    EXPECT_EQ(spikes, 0) << OutlierMethodToString(m);
    EXPECT_GT(kept.size(), 0.97 * clean) << OutlierMethodToString(m);
  }
  EXPECT_EQ(StringToOutlierMethod("pcl"), OutlierMethod::kPcl);
  EXPECT_THROW(StringToOutlierMethod("median"), ConfigError);
}

TEST(Hda, AllHazardFieldFails) {
  const double t = std::tan(15.0 * kDegToRad);
  const Terrain steep = [t](double e, double n) { return t * (e - 0.3 * n); };
  const HdaResult r = CalcHazardMapFromPoints(MakePoints(steep, {}), RoboticConfig(), {0, 0});
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(HdaStatusToString(r.status), "failed");
  EXPECT_FALSE(r.reason.empty());
  EXPECT_GT(r.hazard_fraction, 0.99);
  for (float v : r.cost) ASSERT_TRUE(std::isnan(v));
}

TEST(Hda, HolesAreNeverSafe) {
  // Flat ground with no returns in a 3 m disc at the target and a 1 m wide
  // strip: holes are no data, and no footprint touches them.
  const Terrain flat = [](double, double) { return 1.0; };
  Sampling s;
  s.hole = [](double e, double n) { return e * e + n * n < 9.0 || std::abs(e - 6.0) < 0.5; };
  const HdaConfig c = RoboticConfig();
  const HdaResult r = CalcHazardMapFromPoints(MakePoints(flat, s), c, {0, 0});
  const ElevationGrid& g = r.elevation;
  int i0 = 0, j0 = 0;
  ASSERT_TRUE(g.CellOf(0.0, 0.0, &i0, &j0));
  EXPECT_TRUE(std::isnan(r.hazard[g.index(i0, j0)]));
  ASSERT_TRUE(g.CellOf(6.0, 5.0, &i0, &j0));
  EXPECT_TRUE(std::isnan(r.hazard[g.index(i0, j0)]));
  ASSERT_TRUE(r.ok()) << r.BriefReport();
  EXPECT_GT(r.site_en_m.norm(), 3.0 + 2.0);
  EXPECT_GT(std::abs(r.site_en_m.x() - 6.0), 0.5 + 2.0);
  EXPECT_TRUE(r.site.complete);
  // Every cell of the chosen footprint has data.
  int si = 0, sj = 0;
  ASSERT_TRUE(g.CellOf(r.site_en_m.x(), r.site_en_m.y(), &si, &sj));
  for (int i = si - 20; i <= si + 20; ++i) {
    for (int j = sj - 20; j <= sj + 20; ++j) {
      if (std::hypot(i - si, j - sj) > 20) continue;
      ASSERT_FALSE(std::isnan(g.at(i, j))) << i << " " << j;
    }
  }
  // Only holes: failed.
  ElevationGrid empty = g;
  std::fill(empty.z_m.begin(), empty.z_m.end(), std::numeric_limits<float>::quiet_NaN());
  EXPECT_FALSE(CalcHazardMapFromGrid(empty, c, {0, 0}).ok());
}

TEST(Hda, TruthScoreCountsTheConfusionMatrix) {
  const Eigen::Vector2d rock(2.0, 2.0);
  const Terrain ground = WithRock([](double, double) { return 0.0; }, rock, 0.5);
  const HdaConfig c = RoboticConfig();
  HdaResult r = CalcHazardMapFromPoints(MakePoints(ground, {}), c, {-5, -5});
  ASSERT_TRUE(r.ok());
  ElevationGrid truth = r.elevation;
  for (int i = 0; i < truth.rows; ++i)
    for (int j = 0; j < truth.cols; ++j)
      truth.z_m[truth.index(i, j)] = static_cast<float>(ground(truth.e_of(j), truth.n_of(i)));
  const HdaTruthScore s = ScoreAgainstTruth(r, truth, c);
  EXPECT_GT(s.true_positive, 10);
  EXPECT_EQ(s.false_negative, 0);
  EXPECT_DOUBLE_EQ(s.false_negative_rate, 0.0);
  EXPECT_TRUE(s.site_truly_safe);
  // Declaring one true hazard safe is one false negative.
  int ri = 0, rj = 0;
  ASSERT_TRUE(r.elevation.CellOf(rock.x(), rock.y(), &ri, &rj));
  r.hazard[r.elevation.index(ri, rj)] = 0.0f;
  const HdaTruthScore s2 = ScoreAgainstTruth(r, truth, c);
  EXPECT_EQ(s2.false_negative, 1);
  EXPECT_NEAR(s2.false_negative_rate, 1.0 / (s2.true_positive + 1), 1e-12);
  // A site on the rock is not truly safe.
  r.site_en_m = rock;
  EXPECT_FALSE(ScoreAgainstTruth(r, truth, c).site_truly_safe);
}

TEST(Hda, FramesInMoonFixedCoordinatesGiveTheSameMap) {
  const LandingFrame L(10.0 * kDegToRad, 40.0 * kDegToRad);
  const Terrain plane = [](double e, double) { return 0.05 * e; };
  const std::vector<Eigen::Vector3f> pts = MakePoints(plane, {});
  std::vector<HdaFrame> frames(2);
  for (size_t k = 0; k < pts.size(); ++k)
    frames[k % 2].points_M.push_back(L.ToM(pts[k].cast<double>()));
  const HdaConfig c = RoboticConfig();
  const HdaResult a = CalcHazardMap(frames, L, c);
  EXPECT_EQ(a.frames_used, 2);
  ASSERT_TRUE(a.ok());
  EXPECT_NEAR(a.site.slope_rad, std::atan(0.05), 0.1 * kDegToRad);
  EXPECT_THROW(CalcHazardMap({HdaFrame{}}, L, c), DataError);
}

TEST(HdaConfig, VehicleBlockAndValidation) {
  const ConfigNode ok = ConfigNode::LoadString(
      "hda: {footprint_diameter_m: 4, max_slope_deg: 12, max_roughness_m: 0.25}\n", "v.yaml");
  const HdaVehicleConfig v = LoadHdaVehicleConfig(ok);
  EXPECT_DOUBLE_EQ(v.footprint_diameter_m, 4.0);
  EXPECT_NEAR(v.max_slope_rad, 12.0 * kDegToRad, 1e-15);
  EXPECT_DOUBLE_EQ(v.max_roughness_m, 0.25);
  const HdaVehicleConfig d = LoadHdaVehicleConfig(ConfigNode::LoadString("name: x\n", "v.yaml"));
  EXPECT_DOUBLE_EQ(d.footprint_diameter_m, 12.0);
  EXPECT_DOUBLE_EQ(d.max_roughness_m, 0.30);
  EXPECT_NEAR(d.max_slope_rad, 10.0 * kDegToRad, 1e-15);
  try {
    LoadHdaVehicleConfig(ConfigNode::LoadString("hda: {footprint_diameter_m: -1}\n", "v.yaml"));
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("footprint_diameter_m"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadHdaVehicleConfig(ConfigNode::LoadString("hda: {typo: 1}\n", "v.yaml")),
               ConfigError);
  HdaConfig c;
  c.grid_resolution_m = 5.0;
  EXPECT_THROW(c.Validate(), ConfigError);
  EXPECT_EQ(StringToHdaStatus(HdaStatusToString(HdaStatus::kOk)), HdaStatus::kOk);
  EXPECT_EQ(StringToHdaStatus("failed"), HdaStatus::kFailed);
  EXPECT_THROW(StringToHdaStatus("maybe"), ConfigError);
}

}  // namespace
}  // namespace trnsim
