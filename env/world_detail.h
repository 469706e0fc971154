#pragma once
// Procedural terrain detail as a function of position and level of detail:
// craters, rocks and fBm roughness that exist everywhere in a region, are
// evaluated at any point at any post spacing, and give the same bytes for the
// same request whatever was asked before, on whatever thread or machine.
// Rasters are caches of it (tiles at power-of-two post spacings).
//
// Plane. Features live in the plane of an oblique stereographic projection of
// the geodetic normal about the site (SiteProjection): regular at the site at
// any latitude, poles included, conformal, with scale 1 + (d / 2R)^2 at a
// distance d (3e-5 at 20 km). x is east, y north at the site [m].
//
// Size classes. Crater diameters are split in octaves [D_k, 2 D_k), D_k =
// d_min 2^k (the last one cut at d_max), rocks the same; fBm in octaves of
// wavelength lambda_i = reference_scale / 2^i. Each class tiles the plane with
// square cells of its own size; the features of cell (ix, iy) of class k are
// drawn from a random stream keyed by (seed, kind, k, ix, iy) alone: a Poisson
// count of the class's expected number (Trask / Golombek-Rapp densities as in
// env/procedural.h), uniform positions in the cell, diameters by inversion of
// the class's law, crater degradation tau by the configured model. An fBm
// octave's rotation, offset and lattice seed come from (seed, i) alone, and
// the amplitudes are scaled so that all octaves down to the finest give
// roughness.rms_m.
//
// Level of detail. A request at post spacing s weighs each class by
//   craters, rocks: w = S((D_k / s - 1.5) / 1.5)   (0 below D_k = 1.5 s, 1 from 3 s)
//   fBm octaves:    w = S((lambda_i / s - 2) / 2)  (0 below lambda = 2 s, 1 from 4 s)
// with S the C2 smootherstep on [0, 1]; height varies continuously with s.
// Each class has zero mean over the plane: its expected mean height (density
// times the mean volume of one feature; numerical quadrature over the class's
// diameters and degradations) is subtracted from it. Leaving out the classes
// finer than a tile's posts therefore leaves a low-pass version of the fine
// surface, not a shifted one.
//
//   h(x, y; s) = sum_k w_k (sum of the class's craters - mean_k)
//              + sum_i w_i a_i noise_i(x, y)
//              + max over rocks of (w_k bump)  - sum_k w_k mean_k(rocks)
//
// Craters use the fresh Fassett-Thomson profile with Pike's depth and rim and
// diffusive degradation, rocks hemispheroids or cones, exactly as
// env/procedural.h; a crater or rock is stamped over its footprint only.
//
// Tiles. Level L has posts s_L = finest_m 2^L apart on the plane-aligned grid
// x = i s_L, y = j s_L; tile (L, ti, tj) holds the (kTile + 1)^2 posts from
// (ti kTile, tj kTile) on (one post shared with each neighbour). A request at
// spacing s reads level floor(log2(s / finest_m)) bilinearly. Tiles are kept
// in a cache capped in megabytes; hits, misses and evictions are counted.
// Levels coarse enough that every class has weight 0 hold zeros: their tiles
// are one shared zero tile, never made nor counted.

#include <Eigen/Core>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "env/procedural.h"
#include "env/terrain.h"

namespace trnsim {

class ConfigNode;

/// Oblique stereographic projection of the geodetic normal about a site onto
/// the plane tangent there, on the sphere of the site's Gaussian radius
/// sqrt(M N) (exact scale at the site in every direction to O(e^2 d^2 / R^2)).
class SiteProjection {
 public:
  SiteProjection(double site_lat_rad, double site_lon_rad);
  /// Plane coordinates (east, north) [m] of geodetic (lat, lon).
  Eigen::Vector2d Forward(double lat_rad, double lon_rad) const;
  /// Geodetic (lat, lon) [rad] of plane point (x, y).
  void Inverse(double x_m, double y_m, double* lat_rad, double* lon_rad) const;
  double radius_m() const { return radius_m_; }
  double site_lat_rad() const { return lat0_; }
  double site_lon_rad() const { return lon0_; }

 private:
  double lat0_, lon0_, radius_m_;
  Eigen::Vector3d n0_, e0_, u0_;
};

/// The procedural albedo field, as factors about the camera's normal albedo
/// (1 = the photometry's own): a regional variation, bright ejecta around
/// fresh craters and dark floors in degraded ones, deterministic per seed.
struct WorldAlbedoConfig {
  double regional = 0.12;            ///< amplitude of the regional fBm (fraction)
  double regional_scale_m = 4000.0;  ///< its longest wavelength (3 octaves down)
  double ejecta = 0.25;              ///< brightening at a fresh crater's rim, out to 3 radii
  double floor = 0.15;               ///< darkening of a fully degraded crater's floor
  /// The factors stay in [1 - clamp, 1 + clamp].
  double clamp = 0.3;
};

struct WorldDetailConfig {
  double site_lat_rad = 0.0;  // projection centre
  double site_lon_rad = 0.0;
  // Coverage: a rectangle in the plane [m], centred at (center_east, center_north).
  double center_east_m = 0.0;
  double center_north_m = 0.0;
  double size_east_m = 40000.0;
  double size_north_m = 40000.0;
  double finest_m = 0.1;  // finest post spacing (level 0)
  uint64_t seed = 1;
  // d_min 0: 3 finest_m (full weight at level 0); explicit crater lists are not
  // used here (place them in a procedural layer).
  CraterConfig craters;
  RockConfig rocks;             // d_min 0: 3 finest_m
  RoughnessConfig roughness;    // min_wavelength 0: 4 finest_m
  double cache_mb = 256.0;      // tile cache cap
  double blend_margin_m = 0.0;  // 0: 5 % of the smaller side
  WorldAlbedoConfig albedo;

  /// Throws std::invalid_argument for inconsistent values.
  void Validate() const;
};

/// Reads a WorldDetailConfig from a mapping (keys: site_lat_deg, site_lon_deg,
/// center_m [east, north], size_m [east, north], finest_m, seed, cache_mb,
/// blend_margin_m, craters{...}, rocks{...}, roughness{...} as in
/// env/procedural.h, albedo{regional, regional_scale_m, ejecta, floor,
/// clamp}); `site_lat_deg`/`site_lon_deg` default to the arguments.
WorldDetailConfig LoadWorldDetailConfig(const ConfigNode& node, double default_site_lat_rad = 0.0,
                                        double default_site_lon_rad = 0.0);

/// Tile cache counters.
struct DetailCacheStats {
  int64_t hits = 0;
  int64_t misses = 0;
  int64_t evictions = 0;
  int64_t tiles = 0;  // resident now
  double resident_mb = 0.0;
};

/// The detail field (a pure function of its config) with its tile cache.
class WorldDetail {
 public:
  static constexpr int kTile = 256;  // cells per tile side
  static constexpr int kMaxLevel = 40;

  explicit WorldDetail(const WorldDetailConfig& config);
  ~WorldDetail();
  WorldDetail(const WorldDetail&) = delete;
  WorldDetail& operator=(const WorldDetail&) = delete;

  const WorldDetailConfig& config() const { return cfg_; }
  const SiteProjection& projection() const { return proj_; }
  /// Albedo factors (WorldAlbedoConfig) at the posts of a grid whose post
  /// (c, r) lies at plane point xy_of_grid * (c, r, 1) (an affine map, which
  /// any grid a few km wide in a local tangent frame is, to millimetres):
  /// out[r * cols + c], for posts `spacing_m` apart (craters under 2 posts
  /// are left out). Outside the coverage: 1.
  void CalcAlbedoFactors(const Eigen::Matrix<double, 2, 3>& xy_of_grid, int cols, int rows,
                         double spacing_m, float* out) const;

  /// Exact detail height [m] at plane point (x, y) for post spacing s
  /// (s <= finest_m means the finest level).
  double CalcExact(double x_m, double y_m, double spacing_m) const;
  /// Exact heights on a grid: post (c, r) at (x0 + c s, y0 + r s), row-major
  /// from the south-west post; the same bytes as CalcExact post by post.
  std::vector<float> Generate(double x0_m, double y0_m, double spacing_m, int cols, int rows) const;
  /// Detail height read from the cached tiles of the level for spacing s (bilinear).
  double CalcCached(double x_m, double y_m, double spacing_m) const;
  /// Level whose posts serve spacing s, and its post spacing.
  int LevelFor(double spacing_m) const;
  double LevelSpacing(int level) const;
  /// Whether every class and octave has weight 0 at the level's posts (and so
  /// at every coarser level): its tiles are zero, shared, and never made.
  bool IsEmptyLevel(int level) const;
  /// Posts of tile (level, ti, tj): (kTile + 1)^2 floats, row-major from the south-west.
  std::shared_ptr<const std::vector<float>> Tile(int level, int64_t ti, int64_t tj) const;

  /// Makes the missing tiles of `level` among `tiles` ((ti, tj) pairs), each
  /// one once, over `threads` threads; returns how many it made. Does nothing
  /// (returns 0) when they would fill more than half the cache.
  int PrefetchTiles(int level, const std::vector<std::pair<int64_t, int64_t>>& tiles,
                    int threads) const;

  /// Whether the plane point lies in the coverage rectangle.
  bool InCoverage(double x_m, double y_m) const;
  /// Distance [m] from a plane point inside the coverage to its nearest edge
  /// (negative outside).
  double EdgeDistance(double x_m, double y_m) const;

  /// Every crater / rock of diameter >= d_min_m whose centre lies in the plane
  /// box, with the class's level-of-detail weight at spacing s ignored (truth).
  std::vector<Crater> CratersIn(double x_min, double x_max, double y_min, double y_max,
                                double d_min_m = 0.0) const;
  std::vector<Rock> RocksIn(double x_min, double x_max, double y_min, double y_max,
                            double d_min_m = 0.0) const;

  DetailCacheStats cache_stats() const;
  /// Mean height [m] subtracted from crater class k (for tests).
  int num_crater_classes() const;
  double crater_class_mean(int k) const;

 private:
  struct Impl;
  WorldDetailConfig cfg_;
  SiteProjection proj_;
  std::unique_ptr<Impl> impl_;
};

/// The detail as a TerrainSource (add it to a TerrainStack in `add` mode): NaN
/// outside its coverage; CalcHeightAt reads the level for the asked spacing
/// from the tile cache.
class WorldDetailTerrain final : public TerrainSource {
 public:
  explicit WorldDetailTerrain(const WorldDetailConfig& config);
  ~WorldDetailTerrain() override;
  double CalcHeight(double lat_rad, double lon_rad) const override;
  double CalcHeightAt(double lat_rad, double lon_rad, double spacing_m) const override;
  bool Covers(double lat_rad, double lon_rad) const override;
  GeoBox bounds() const override { return bounds_; }
  double resolution_m() const override { return detail_.config().finest_m; }
  std::string description() const override;
  bool has_levels_of_detail() const override { return true; }
  /// The tiles that the grid's posts read: found from every 32nd post of
  /// every 32nd row (and the last ones) mapped into the plane; a tile that
  /// only a sliver of the grid between those posts reads is made on demand.
  void PrefetchGrid(const GeoGrid& grid, double spacing_m, int threads) const override;
  double CalcEdgeDistance_m(double lat_rad, double lon_rad) const override;

  const WorldDetail& detail() const { return detail_; }

 private:
  WorldDetail detail_;
  GeoBox bounds_;
};

}  // namespace trnsim
