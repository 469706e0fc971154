// Procedural detail as a function (env/world_detail.h): the projection, the
// determinism of grids and tiles, the levels of detail, the feature statistics,
// the tile cache, and a site at the pole.

#include "env/world_detail.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <thread>
#include <vector>

#include "core/config.h"
#include "core/errors.h"
#include "core/threads.h"
#include "env/geo_raster.h"
#include "env/moon.h"
#include "env/terrain_stack.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

constexpr double kDeg = kPi / 180.0;

WorldDetailConfig SmallConfig() {
  WorldDetailConfig c;
  c.site_lat_rad = 10.0 * kDeg;
  c.site_lon_rad = 20.0 * kDeg;
  c.size_east_m = 20000.0;
  c.size_north_m = 20000.0;
  c.finest_m = 0.25;
  c.seed = 7;
  c.craters.d_max_m = 64.0;
  c.rocks.d_max_m = 2.0;
  c.roughness.reference_scale_m = 64.0;
  c.roughness.rms_m = 0.5;
  return c;
}

bool SameBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(SiteProjection, RoundTripsAndKeepsTheScaleAtAnyLatitude) {
  const Ellipsoid& ell = Ellipsoid::Moon();
  for (const double lat0 : {0.0, 45.0, -84.8, -89.5, 90.0}) {
    const SiteProjection p(lat0 * kDeg, 33.0 * kDeg);
    const Eigen::Vector3d site = ell.CalcCartesian({lat0 * kDeg, 33.0 * kDeg, 0.0});
    for (const double az : {0.0, 1.0, 2.5, 4.0}) {
      for (const double d : {10.0, 1000.0, 20000.0}) {
        const double x = d * std::sin(az), y = d * std::cos(az);
        double lat = 0, lon = 0;
        p.Inverse(x, y, &lat, &lon);
        const Eigen::Vector2d q = p.Forward(lat, lon);
        EXPECT_LT((q - Eigen::Vector2d(x, y)).norm(), 1e-6) << lat0 << " " << az << " " << d;
        // Plane distance against the chord between the surface points: the
        // projection's scale (1 + (d/2R)^2) and the ellipsoid's departure from
        // the Gaussian sphere stay far below 1e-3.
        const double chord = (ell.CalcCartesian({lat, lon, 0.0}) - site).norm();
        EXPECT_NEAR(chord / d, 1.0, 1e-3) << lat0 << " " << az << " " << d;
      }
    }
  }
}

TEST(ProceduralKernels, RowNoiseAndProfileLookupGiveThePointFunctionsBits) {
  std::vector<double> x, y;
  for (int i = 0; i < 500; ++i) {
    x.push_back(-3.7 + 0.013 * i);  // runs within lattice cells, negatives included
    y.push_back(2.1 - 0.007 * i);
  }
  x.push_back(1e9 + 0.5);
  y.push_back(-1e9 - 0.25);
  std::vector<double> out(x.size());
  CalcGradientNoiseRow(99, x.data(), y.data(), static_cast<int>(x.size()), out.data());
  for (size_t i = 0; i < x.size(); ++i) {
    const double p = CalcGradientNoise(99, x[i], y[i]);
    ASSERT_EQ(std::memcmp(&p, &out[i], sizeof p), 0) << i;
  }
  for (const double tau : {0.0, 0.003, 0.05, 0.31, 0.5}) {
    const CraterProfileLookup g(tau);
    for (double r = 0.0; r < 4.2; r += 0.0173) {
      const double a = g(r), b = CalcCraterProfileNormalized(r, tau);
      ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << tau << " " << r;
    }
  }
}

TEST(WorldDetail, AGridIsTheSameBytesAsItsPostsAskedOneByOne) {
  const WorldDetail w(SmallConfig());
  // Exactly representable coordinates, so that x0 + c s is the same double
  // in the grid and in the single-point request.
  const double x0 = 1000.0, y0 = -500.0;
  for (const double s : {0.25, 1.0, 4.0}) {
    const int cols = 40, rows = 24;
    const std::vector<float> g = w.Generate(x0, y0, s, cols, rows);
    for (int r = 0; r < rows; r += 3) {
      for (int c = 0; c < cols; c += 5) {
        const auto p = static_cast<float>(w.CalcExact(x0 + c * s, y0 + r * s, s));
        ASSERT_TRUE(SameBits(g[static_cast<size_t>(r) * cols + c], p))
            << "s " << s << " post " << c << "," << r;
      }
    }
    // A window of the grid, generated on its own, has the same bytes.
    const std::vector<float> sub = w.Generate(x0 + 8 * s, y0 + 4 * s, s, 16, 8);
    for (int r = 0; r < 8; ++r) {
      for (int c = 0; c < 16; ++c) {
        ASSERT_TRUE(SameBits(sub[static_cast<size_t>(r) * 16 + c],
                             g[static_cast<size_t>(r + 4) * cols + c + 8]));
      }
    }
  }
}

TEST(WorldDetail, TilesDoNotDependOnOrderThreadsOrInstance) {
  const WorldDetailConfig cfg = SmallConfig();
  const WorldDetail a(cfg), b(cfg);
  std::vector<std::shared_ptr<const std::vector<float>>> ta, tb(6);
  for (int k = 0; k < 6; ++k) ta.push_back(a.Tile(k % 3, k - 3, 2 - k));
  std::thread t1([&] {
    for (int k = 5; k >= 0; k -= 2) tb[k] = b.Tile(k % 3, k - 3, 2 - k);
  });
  std::thread t2([&] {
    for (int k = 4; k >= 0; k -= 2) tb[k] = b.Tile(k % 3, k - 3, 2 - k);
  });
  t1.join();
  t2.join();
  for (int k = 0; k < 6; ++k) {
    ASSERT_EQ(ta[k]->size(),
              static_cast<size_t>((WorldDetail::kTile + 1) * (WorldDetail::kTile + 1)));
    EXPECT_EQ(std::memcmp(ta[k]->data(), tb[k]->data(), ta[k]->size() * sizeof(float)), 0) << k;
  }
  // Neighbouring tiles share their edge posts.
  const auto left = a.Tile(0, 0, 0), right = a.Tile(0, 1, 0);
  const int n = WorldDetail::kTile + 1;
  for (int r = 0; r < n; r += 17) {
    EXPECT_TRUE(SameBits((*left)[static_cast<size_t>(r) * n + n - 1],
                         (*right)[static_cast<size_t>(r) * n]));
  }
  // Another seed gives other terrain.
  WorldDetailConfig other = cfg;
  other.seed = 8;
  const WorldDetail c(other);
  EXPECT_NE(std::memcmp(c.Tile(0, 0, 0)->data(), left->data(), left->size() * sizeof(float)), 0);
}

TEST(WorldDetail, TheCacheServesTheTilesPostsAndEvictsUnderItsCap) {
  WorldDetailConfig cfg = SmallConfig();
  cfg.cache_mb = 1.0;  // four tiles
  const WorldDetail w(cfg);
  const double s0 = cfg.finest_m, span = WorldDetail::kTile * s0;
  for (int k = 0; k < 10; ++k) {
    const double x = (k + 0.5) * span, y = -0.5 * span;
    // A post of level 0 reads back exactly the exact value there.
    const double xp = std::floor(x / s0) * s0, yp = std::floor(y / s0) * s0;
    EXPECT_EQ(static_cast<float>(w.CalcCached(xp, yp, s0)),
              static_cast<float>(w.CalcExact(xp, yp, s0)));
  }
  const DetailCacheStats st = w.cache_stats();
  EXPECT_EQ(st.misses, 10);
  EXPECT_EQ(st.tiles, 4);
  EXPECT_EQ(st.evictions, 6);
  // Between posts: bilinear, within the posts' range.
  const double x = 3.3 * s0, y = 7.6 * s0;
  const double h = w.CalcCached(x, y, s0);
  const double lo = std::min({w.CalcExact(3 * s0, 7 * s0, s0), w.CalcExact(4 * s0, 7 * s0, s0),
                              w.CalcExact(3 * s0, 8 * s0, s0), w.CalcExact(4 * s0, 8 * s0, s0)});
  const double hi = std::max({w.CalcExact(3 * s0, 7 * s0, s0), w.CalcExact(4 * s0, 7 * s0, s0),
                              w.CalcExact(3 * s0, 8 * s0, s0), w.CalcExact(4 * s0, 8 * s0, s0)});
  EXPECT_GE(h, lo - 1e-6);
  EXPECT_LE(h, hi + 1e-6);
  EXPECT_EQ(w.LevelFor(0.1), 0);
  EXPECT_EQ(w.LevelFor(0.25), 0);
  EXPECT_EQ(w.LevelFor(0.6), 1);
  EXPECT_EQ(w.LevelFor(1.0), 2);
}

TEST(WorldDetail, LevelsCoarserThanEveryClassAreZeroAndNeverMade) {
  const WorldDetailConfig cfg = SmallConfig();  // craters < 64 m, fBm from 64 m, rocks < 2 m
  const WorldDetail w(cfg);
  // The coarsest crater class is [48, 64) m (weight 0 from s = 48 / 1.5 =
  // 32 m) and the longest octave 64 m (weight 0 from s = 64 / 2 = 32 m):
  // level 7 (32 m posts) is the first empty one.
  EXPECT_FALSE(w.IsEmptyLevel(6));
  EXPECT_TRUE(w.IsEmptyLevel(7));
  EXPECT_TRUE(w.IsEmptyLevel(WorldDetail::kMaxLevel));
  const DetailCacheStats before = w.cache_stats();
  for (int level = 7; level <= 12; ++level) {
    const double s = w.LevelSpacing(level);
    // What a made tile would hold: exactly zero.
    const std::vector<float> made = w.Generate(-1234.5, 987.0, s, 9, 9);
    for (float v : made) EXPECT_TRUE(SameBits(v, 0.0f)) << level;
    EXPECT_EQ(w.CalcCached(-1234.5 + 0.3 * s, 987.0, s), 0.0);
    const auto tile = w.Tile(level, 3, -2);
    ASSERT_EQ(tile->size(),
              static_cast<size_t>((WorldDetail::kTile + 1) * (WorldDetail::kTile + 1)));
    for (float v : *tile) ASSERT_TRUE(SameBits(v, 0.0f));
    EXPECT_EQ(w.PrefetchTiles(level, {{0, 0}, {1, 0}}, 2), 0);
  }
  const DetailCacheStats after = w.cache_stats();
  EXPECT_EQ(after.misses, before.misses);
  EXPECT_EQ(after.hits, before.hits);
  EXPECT_EQ(after.tiles, 0);
  // The finest non-empty level still holds relief.
  const std::vector<float> fine = w.Generate(0.0, 0.0, w.LevelSpacing(6), 64, 64);
  double max_abs = 0.0;
  for (float v : fine) max_abs = std::max(max_abs, std::abs(static_cast<double>(v)));
  EXPECT_GT(max_abs, 0.01);
}

TEST(WorldDetailTerrain, SamplingAGridAtASpacingReadsThatLevelOnly) {
  WorldDetailConfig cfg = SmallConfig();
  cfg.cache_mb = 256.0;
  // A 3 km x 2 km grid at 12 m posts (a TRN map's): level 5 (8 m posts,
  // tiles of 2 km), a handful of tiles, where exact heights would make a
  // finest-level tile for every post.
  const GeoGrid g = MakeLocalGrid(
      cfg.site_lat_rad, cfg.site_lon_rad + 2000.0 / Ellipsoid::Moon().a(), 3000.0, 2000.0, 12.0);
  const WorldDetailTerrain t(cfg);
  const GeoRaster dem = SampleTerrain(t, g, 12.0);
  const DetailCacheStats st = t.detail().cache_stats();
  EXPECT_LE(st.misses, 6);
  EXPECT_GE(st.misses, 1);
  bool any_differs = false;
  for (int r = 0; r < g.rows; r += 7) {
    for (int c = 0; c < g.cols; c += 5) {
      const double lat = g.lat_of_row(r), lon = g.lon_of_col(c);
      ASSERT_EQ(dem.at(r, c), static_cast<float>(t.CalcHeightAt(lat, lon, 12.0)));
      any_differs = any_differs || dem.at(r, c) != static_cast<float>(t.CalcHeight(lat, lon));
    }
  }
  EXPECT_TRUE(any_differs);  // not point samples of the finest level
}

TEST(WorldDetailTerrain, PrefetchingAGridMakesEachTileItReadsOnceAndChangesNoHeight) {
  WorldDetailConfig cfg = SmallConfig();
  cfg.cache_mb = 256.0;
  // A lat/lon grid of 1 km at 0.5 m posts about a point 3 km north-east of
  // the site: level 1, tiles of 128 m, about 80 of them.
  const GeoGrid g =
      MakeLocalGrid(cfg.site_lat_rad + 3000.0 / Ellipsoid::Moon().a(),
                    cfg.site_lon_rad + 3000.0 / Ellipsoid::Moon().a(), 1000.0, 1000.0, 0.5);
  const double spacing = 0.5;
  // Every tile the posts read, post by post.
  const WorldDetailTerrain t(cfg);
  const int level = t.detail().LevelFor(spacing);
  ASSERT_EQ(level, 1);
  const double sl = t.detail().LevelSpacing(level);
  std::set<std::pair<int64_t, int64_t>> read;
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      const Eigen::Vector2d q = t.detail().projection().Forward(g.lat_of_row(r), g.lon_of_col(c));
      read.emplace(static_cast<int64_t>(std::floor(std::floor(q.x() / sl) / WorldDetail::kTile)),
                   static_cast<int64_t>(std::floor(std::floor(q.y() / sl) / WorldDetail::kTile)));
    }
  }
  ASSERT_GT(read.size(), 60u);

  t.PrefetchGrid(g, spacing, 2);
  const DetailCacheStats after_prefetch = t.detail().cache_stats();
  EXPECT_EQ(after_prefetch.misses, static_cast<int64_t>(read.size()));
  EXPECT_EQ(after_prefetch.tiles, static_cast<int64_t>(read.size()));
  // Two threads on alternate rows then find every tile made.
  std::vector<float> h(static_cast<size_t>(g.rows) * g.cols);
  ParallelFor(g.rows, 2, [&](int r) {
    for (int c = 0; c < g.cols; ++c) {
      h[static_cast<size_t>(r) * g.cols + c] =
          static_cast<float>(t.CalcHeightAt(g.lat_of_row(r), g.lon_of_col(c), spacing));
    }
  });
  EXPECT_EQ(t.detail().cache_stats().misses, after_prefetch.misses);
  // The same bytes as without the prefetch; a second prefetch makes nothing.
  const WorldDetailTerrain fresh(cfg);
  for (int r = 0; r < g.rows; r += 7) {
    for (int c = 0; c < g.cols; c += 5) {
      ASSERT_TRUE(SameBits(
          h[static_cast<size_t>(r) * g.cols + c],
          static_cast<float>(fresh.CalcHeightAt(g.lat_of_row(r), g.lon_of_col(c), spacing))))
          << r << " " << c;
    }
  }
  t.PrefetchGrid(g, spacing, 2);
  EXPECT_EQ(t.detail().cache_stats().misses, after_prefetch.misses);

  // Tiles that would fill more than half the cache are left to be made on demand.
  WorldDetailConfig small = cfg;
  small.cache_mb = 1.0;  // four tiles
  const WorldDetailTerrain capped(small);
  capped.PrefetchGrid(g, spacing, 2);
  EXPECT_EQ(capped.detail().cache_stats().misses, 0);
}

TEST(WorldDetail, ACoarseLevelIsALowPassOfTheFineOne) {
  const WorldDetail w(SmallConfig());
  // Fine posts 0.25 m over 256 m; coarse posts 4 m over the same ground.
  const double s = 0.25, S = 4.0;
  const int nf = 1024, f = static_cast<int>(S / s), nc = nf / f;
  const std::vector<float> fine = w.Generate(0.0, 0.0, s, nf, nf);
  const std::vector<float> coarse = w.Generate(0.5 * (S - s), 0.5 * (S - s), S, nc, nc);
  std::vector<double> box, co;
  double diff = 0, var = 0;
  for (int R = 0; R < nc; ++R) {
    for (int C = 0; C < nc; ++C) {
      double sum = 0;
      for (int r = 0; r < f; ++r) {
        for (int c = 0; c < f; ++c) sum += fine[static_cast<size_t>(R * f + r) * nf + C * f + c];
      }
      box.push_back(sum / (f * f));
      co.push_back(coarse[static_cast<size_t>(R) * nc + C]);
      diff += co.back() - box.back();
      var += co.back() * co.back();
    }
  }
  const double n = static_cast<double>(co.size());
  EXPECT_GE(testing::CalcCorrelation(box, co), 0.9);
  // No offset between the levels: the classes left out have zero mean.
  EXPECT_LT(std::abs(diff / n), 0.1 * std::sqrt(var / n));
}

TEST(WorldDetail, CratersAndRocksFollowTheirLaws) {
  WorldDetailConfig cfg = SmallConfig();
  cfg.craters.d_max_m = 100.0;
  const WorldDetail w(cfg);
  const double side = 4000.0, d_min = 6.0;
  const std::vector<Crater> cr = w.CratersIn(-0.5 * side, 0.5 * side, 0.0, side, d_min);
  const double expected = CalcExpectedCraterDensity(cfg.craters, d_min, 100.0) * side * side;
  EXPECT_NEAR(static_cast<double>(cr.size()), expected, 4.0 * std::sqrt(expected));
  for (const Crater& c : cr) {
    ASSERT_GE(c.diameter_m, d_min);
    ASSERT_LT(c.diameter_m, 100.0 + 1e-9);
    ASSERT_GE(c.tau, 0.0);
    ASSERT_LE(c.tau, cfg.craters.tau_max);
  }
  const double rs = 1000.0, r_min = 0.75;  // about 2500 rocks
  const std::vector<Rock> rk = w.RocksIn(0.0, rs, 0.0, rs, r_min);
  double area = 0.0;
  for (const Rock& r : rk) area += kPi * r.diameter_m * r.diameter_m / 4.0;
  const double f = CalcExpectedRockAreaFraction(cfg.rocks.k, r_min, cfg.rocks.d_max_m);
  EXPECT_NEAR(area / (rs * rs), f, 0.1 * f);
  // The same box asked twice, or as two halves, gives the same features.
  const std::vector<Crater> west = w.CratersIn(-0.5 * side, 0.0, 0.0, side, d_min);
  const std::vector<Crater> east = w.CratersIn(0.0, 0.5 * side, 0.0, side, d_min);
  EXPECT_EQ(west.size() + east.size(), cr.size());
}

TEST(WorldDetail, RoughnessHasItsRmsAndTheFieldItsZeroMean) {
  WorldDetailConfig cfg = SmallConfig();
  cfg.craters.enabled = false;
  cfg.rocks.enabled = false;
  cfg.roughness.reference_scale_m = 32.0;
  cfg.roughness.rms_m = 0.4;
  const WorldDetail w(cfg);
  const std::vector<float> g = w.Generate(0.0, 0.0, 0.25, 1024, 1024);  // 256 m, 8 wavelengths
  double m = 0, m2 = 0;
  for (const float v : g) {
    m += v;
    m2 += static_cast<double>(v) * v;
  }
  m /= g.size();
  const double rms = std::sqrt(m2 / g.size() - m * m);
  EXPECT_NEAR(rms, 0.4, 0.08);

  // Craters and rocks: the class means are subtracted, so a wide area averages
  // near zero where the raw craters alone (bowls deeper than rims are high)
  // would not.
  WorldDetailConfig cc = SmallConfig();
  cc.roughness.enabled = false;
  cc.craters.d_max_m = 16.0;
  const WorldDetail wc(cc);
  double mean_sub = 0.0;
  for (int k = 0; k < wc.num_crater_classes(); ++k) mean_sub += wc.crater_class_mean(k);
  const std::vector<float> h = wc.Generate(0.0, 0.0, 1.0, 1024, 1024);
  double hm = 0, hm2 = 0;
  for (const float v : h) {
    hm += v;
    hm2 += static_cast<double>(v) * v;
  }
  hm /= h.size();
  const double h_rms = std::sqrt(hm2 / h.size());
  EXPECT_GT(std::abs(mean_sub), 0.05 * h_rms);  // the correction is not negligible
  EXPECT_LT(std::abs(hm), 0.1 * h_rms);
}

TEST(WorldDetailTerrain, ASiteAtThePoleWorksLikeOneAtTheEquator) {
  WorldDetailConfig cfg = SmallConfig();
  cfg.site_lat_rad = -89.5 * kDeg;
  cfg.site_lon_rad = 45.0 * kDeg;
  cfg.size_east_m = 40000.0;
  cfg.size_north_m = 40000.0;  // the pole lies 15 km from the site, inside
  const WorldDetailTerrain t(cfg);
  EXPECT_DOUBLE_EQ(t.bounds().lat_min_rad, -kPi / 2);
  EXPECT_TRUE(t.Covers(-89.5 * kDeg, 45.0 * kDeg));
  EXPECT_TRUE(t.Covers(-90.0 * kDeg, 0.0));
  EXPECT_TRUE(t.Covers(-89.9 * kDeg, -135.0 * kDeg));
  EXPECT_FALSE(t.Covers(-88.0 * kDeg, 45.0 * kDeg));  // 45 km from the site
  for (const double lon : {45.0, -135.0, 170.0}) {
    EXPECT_TRUE(std::isfinite(t.CalcHeight(-89.9 * kDeg, lon * kDeg))) << lon;
  }
  EXPECT_TRUE(std::isnan(t.CalcHeight(-88.0 * kDeg, 45.0 * kDeg)));

  // In a stack: full weight at the site, none outside, heights continuous
  // across the pole (two points 2 m apart on either side of it).
  TerrainStack stack;
  stack.AddLayer(std::make_unique<WorldDetailTerrain>(cfg), {BlendMode::kAdd, 2000.0});
  EXPECT_DOUBLE_EQ(stack.CalcLayerWeight(0, -89.5 * kDeg, 45.0 * kDeg), 1.0);
  EXPECT_DOUBLE_EQ(stack.CalcLayerWeight(0, -88.0 * kDeg, 45.0 * kDeg), 0.0);
  const double d = 1.0 / Ellipsoid::Moon().a();
  const double ha = stack.CalcHeight(-kPi / 2 + d, 0.0), hb = stack.CalcHeight(-kPi / 2 + d, kPi);
  EXPECT_LT(std::abs(ha - hb), 0.5);
}

TEST(WorldDetail, AlbedoVariesAboutTheNormalAlbedoWithBrightFreshEjectaAndDarkOldFloors) {
  const WorldDetail w(SmallConfig());
  // A 1200 m x 1200 m grid at 2 m posts about the plane's origin.
  constexpr int n = 601;
  constexpr double s = 2.0;
  Eigen::Matrix<double, 2, 3> A;
  A << s, 0, -600.0, 0, s, -600.0;
  std::vector<float> f(n * n), again(n * n);
  w.CalcAlbedoFactors(A, n, n, s, f.data());
  w.CalcAlbedoFactors(A, n, n, s, again.data());
  EXPECT_EQ(0, std::memcmp(f.data(), again.data(), f.size() * sizeof(float)));
  double sum = 0, sum2 = 0, lo = 9, hi = -9;
  for (float v : f) {
    sum += v;
    sum2 += v * v;
    lo = std::min(lo, static_cast<double>(v));
    hi = std::max(hi, static_cast<double>(v));
  }
  const double mean = sum / f.size(), rms = std::sqrt(sum2 / f.size() - mean * mean);
  RecordProperty("albedo_mean", std::to_string(mean));
  RecordProperty("albedo_rms", std::to_string(rms));
  RecordProperty("albedo_range", std::to_string(lo) + " " + std::to_string(hi));
  // +-20-30 % about the normal albedo, clamped at 30 %.
  EXPECT_NEAR(mean, 1.0, 0.08);
  EXPECT_GT(rms, 0.05);
  EXPECT_LT(rms, 0.2);
  EXPECT_GE(lo, 0.7 - 1e-6);
  EXPECT_LE(hi, 1.3 + 1e-6);
  EXPECT_LT(lo, 0.85);
  EXPECT_GT(hi, 1.15);
  // A window of the grid on its own gives the same factors.
  Eigen::Matrix<double, 2, 3> B = A;
  B.col(2) += Eigen::Vector2d(100 * s, 50 * s);
  std::vector<float> win(50 * 40);
  w.CalcAlbedoFactors(B, 50, 40, s, win.data());
  for (int r = 0; r < 40; ++r) {
    for (int c = 0; c < 50; ++c) {
      ASSERT_FLOAT_EQ(win[r * 50 + c], f[(r + 50) * n + (c + 100)]) << r << " " << c;
    }
  }
  // Fresh craters' rims are brighter than their surroundings at 3 radii;
  // degraded craters' floors darker.
  auto at = [&](double x, double y) {
    const int c = static_cast<int>(std::lround((x + 600.0) / s));
    const int r = static_cast<int>(std::lround((y + 600.0) / s));
    return (c >= 0 && c < n && r >= 0 && r < n) ? f[r * n + c] : std::nanf("");
  };
  double fresh_gain = 0, old_gain = 0;
  int fresh = 0, old = 0;
  for (const Crater& q : w.CratersIn(-450, 450, -450, 450, 24.0)) {
    const double R = 0.5 * q.diameter_m;
    double rim = 0, far = 0, floor = 0;
    for (int k = 0; k < 8; ++k) {
      const double t = k * kPi / 4;
      rim += at(q.x_m + 1.1 * R * std::cos(t), q.y_m + 1.1 * R * std::sin(t)) / 8;
      far += at(q.x_m + 3.2 * R * std::cos(t), q.y_m + 3.2 * R * std::sin(t)) / 8;
      floor += at(q.x_m + 0.3 * R * std::cos(t), q.y_m + 0.3 * R * std::sin(t)) / 8;
    }
    if (!std::isfinite(rim + far + floor)) continue;
    // tau runs from 0 (fresh) to the config's tau_max.
    const double cap = SmallConfig().craters.tau_max;
    if (q.tau < 0.3 * cap) {
      fresh_gain += rim - far;
      ++fresh;
    } else if (q.tau > 0.7 * cap) {
      old_gain += floor - far;
      ++old;
    }
  }
  ASSERT_GT(fresh, 3);
  ASSERT_GT(old, 3);
  RecordProperty("fresh_rim_gain", std::to_string(fresh_gain / fresh));
  RecordProperty("old_floor_gain", std::to_string(old_gain / old));
  EXPECT_GT(fresh_gain / fresh, 0.05);
  EXPECT_LT(old_gain / old, -0.03);
}

TEST(WorldDetailConfig, LoadsAsAStackLayerAndNamesABadKey) {
  const ConfigNode ok = ConfigNode::LoadString(
      "site: {lat_deg: -89.5, lon_deg: 10.0}\n"
      "layers:\n"
      "  - detail: {size_m: [8000, 8000], finest_m: 0.5, seed: 3, craters: {d_max_m: 50}}\n",
      "world.yaml");
  const TerrainStackConfig cfg = LoadTerrainStackConfig(ok);
  ASSERT_EQ(cfg.layers.size(), 1u);
  EXPECT_EQ(cfg.layers[0].kind, TerrainLayerConfig::Kind::kDetail);
  EXPECT_NEAR(cfg.layers[0].detail.site_lat_rad, -89.5 * kDeg, 1e-12);
  EXPECT_EQ(cfg.layers[0].detail.seed, 3u);
  EXPECT_DOUBLE_EQ(cfg.layers[0].options.blend_margin_m, 400.0);
  const auto stack = MakeTerrainStack(cfg);
  EXPECT_TRUE(std::isfinite(stack->CalcHeight(-89.5 * kDeg, 10.0 * kDeg)));

  const ConfigNode bad = ConfigNode::LoadString(
      "site: {lat_deg: 0.0, lon_deg: 0.0}\n"
      "layers:\n"
      "  - detail: {size_m: [8000, 8000], finest_m: 0}\n",
      "world.yaml");
  try {
    (void)LoadTerrainStackConfig(bad);
    FAIL() << "finest_m 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("finest_m"), std::string::npos) << e.what();
  }
  const ConfigNode no_site =
      ConfigNode::LoadString("layers:\n  - detail: {size_m: [8000, 8000]}\n", "world.yaml");
  EXPECT_THROW((void)LoadTerrainStackConfig(no_site), ConfigError);
}

}  // namespace
}  // namespace trnsim
