#include "env/world_detail.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <list>
#include <mutex>
#include <stdexcept>
#include <unordered_map>

#include "core/config.h"
#include "core/rng.h"
#include "core/threads.h"
#include "env/geo_raster.h"
#include "env/moon.h"

namespace trnsim {

// ---------------------------------------------------------------- projection

SiteProjection::SiteProjection(double lat0, double lon0) : lat0_(lat0), lon0_(lon0) {
  const Ellipsoid& e = Ellipsoid::Moon();
  const double sl = std::sin(lat0), cl = std::cos(lat0);
  const double w = 1.0 - e.e2() * sl * sl;
  const double n_rad = e.a() / std::sqrt(w);
  const double m_rad = e.a() * (1.0 - e.e2()) / (w * std::sqrt(w));
  radius_m_ = std::sqrt(n_rad * m_rad);
  n0_ = Eigen::Vector3d(cl * std::cos(lon0), cl * std::sin(lon0), sl);
  e0_ = Eigen::Vector3d(-std::sin(lon0), std::cos(lon0), 0.0);
  u0_ = n0_.cross(e0_);  // north
}

Eigen::Vector2d SiteProjection::Forward(double lat, double lon) const {
  const double cl = std::cos(lat);
  const Eigen::Vector3d n(cl * std::cos(lon), cl * std::sin(lon), std::sin(lat));
  const double k = 2.0 * radius_m_ / (1.0 + n0_.dot(n));
  return {k * e0_.dot(n), k * u0_.dot(n)};
}

void SiteProjection::Inverse(double x, double y, double* lat, double* lon) const {
  const double a = x / (2.0 * radius_m_), b = y / (2.0 * radius_m_);
  const double rho2 = a * a + b * b;
  const Eigen::Vector3d n = ((1.0 - rho2) * n0_ + 2.0 * a * e0_ + 2.0 * b * u0_) / (1.0 + rho2);
  *lat = std::atan2(n.z(), std::hypot(n.x(), n.y()));  // well conditioned at the poles
  *lon = std::atan2(n.y(), n.x());
}

// ---------------------------------------------------------------- config

void WorldDetailConfig::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("terrain detail: " + m); };
  if (!(std::abs(site_lat_rad) <= kPi / 2)) fail("site latitude must be in [-90, 90] deg");
  if (!(finest_m >= 1e-3 && finest_m <= 1e3)) fail("finest_m must be in [0.001, 1000] m");
  if (!(size_east_m > 0) || !(size_north_m > 0)) fail("size must be positive");
  if (!(cache_mb >= 1.0)) fail("cache_mb must be >= 1");
  if (craters.enabled) {
    if (craters.sfd_k < 0 || !(craters.sfd_exponent > 0)) fail("bad crater size-frequency law");
    if (craters.tau_max < 0 || craters.tau_max > 0.5) fail("craters tau_max must be in [0, 0.5]");
    if (!craters.list.empty()) fail("explicit craters belong in a procedural layer");
  }
  if (rocks.enabled && (rocks.k < 0 || !(rocks.height_ratio > 0))) fail("bad rock parameters");
  if (roughness.enabled && (!(roughness.hurst > 0) || roughness.hurst > 1 || roughness.rms_m < 0 ||
                            !(roughness.reference_scale_m > 0))) {
    fail("bad roughness parameters");
  }
}

WorldDetailConfig LoadWorldDetailConfig(const ConfigNode& node, double default_lat,
                                        double default_lon) {
  WorldDetailConfig cfg;
  cfg.site_lat_rad = default_lat;
  cfg.site_lon_rad = default_lon;
  node.ReadDegrees("site_lat_deg", &cfg.site_lat_rad);
  node.CheckRange("site_lat_deg", cfg.site_lat_rad * kRadToDeg, -90.0, 90.0);
  node.ReadDegrees("site_lon_deg", &cfg.site_lon_rad);
  node.CheckRange("site_lon_deg", cfg.site_lon_rad * kRadToDeg, -360.0, 360.0);
  Eigen::Vector2d center(cfg.center_east_m, cfg.center_north_m);
  node.Read("center_m", &center);
  if (!(center.cwiseAbs().maxCoeff() <= 2.0e6)) {
    node.Fail("center_m", "both offsets must be within 2000 km of the site");
  }
  cfg.center_east_m = center.x();
  cfg.center_north_m = center.y();
  Eigen::Vector2d size(cfg.size_east_m, cfg.size_north_m);
  node.Read("size_m", &size);
  if (!(size.x() > 0) || !(size.y() > 0) || size.maxCoeff() > 2.0e6) {
    node.Fail("size_m", "both sizes must be in (0, 2000000] m");
  }
  cfg.size_east_m = size.x();
  cfg.size_north_m = size.y();
  node.Read("finest_m", &cfg.finest_m);
  node.CheckRange("finest_m", cfg.finest_m, 1e-3, 1e3);
  node.Read("seed", &cfg.seed);
  node.Read("cache_mb", &cfg.cache_mb);
  node.CheckRange("cache_mb", cfg.cache_mb, 1.0, 1e6);
  node.Read("blend_margin_m", &cfg.blend_margin_m);
  node.CheckRange("blend_margin_m", cfg.blend_margin_m, 0.0, 1e6);
  // Defaults for a track-wide detail field: craters from a few posts up to
  // 200 m (larger ones come from the base), roughness from 200 m down.
  cfg.craters.d_max_m = 200.0;
  cfg.roughness.reference_scale_m = 200.0;
  cfg.roughness.rms_m = 1.0;
  cfg.rocks.d_max_m = 3.0;
  if (node.Child("craters").Has("list")) {
    node.Child("craters").Fail("list", "explicit craters belong in a procedural layer");
  }
  LoadProceduralFeatureConfigs(node, &cfg.craters, &cfg.rocks, &cfg.roughness);
  if (node.Has("albedo")) {
    const ConfigNode a = node.Child("albedo");
    WorldAlbedoConfig& al = cfg.albedo;
    a.Read("regional", &al.regional);
    a.CheckRange("regional", al.regional, 0.0, 0.5);
    a.Read("regional_scale_m", &al.regional_scale_m);
    a.CheckRange("regional_scale_m", al.regional_scale_m, 1.0, 1e6);
    a.Read("ejecta", &al.ejecta);
    a.CheckRange("ejecta", al.ejecta, 0.0, 1.0);
    a.Read("floor", &al.floor);
    a.CheckRange("floor", al.floor, 0.0, 0.9);
    a.Read("clamp", &al.clamp);
    a.CheckRange("clamp", al.clamp, 0.0, 0.9);
    a.Finish();
  }
  node.Finish();
  try {
    cfg.Validate();
  } catch (const std::invalid_argument& e) {
    node.Fail("finest_m", e.what());
  }
  return cfg;
}

// ---------------------------------------------------------------- the field

namespace {

inline uint64_t Mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// The key of a cell's random stream: a function of these five values only.
uint64_t CellKey(uint64_t seed, uint64_t kind, int k, int64_t ix, int64_t iy) {
  uint64_t h = Mix64(seed ^ 0x5851F42D4C957F2DULL);
  h = Mix64(h ^ (kind * 0x9E3779B97F4A7C15ULL));
  h = Mix64(h ^ static_cast<uint64_t>(k));
  h = Mix64(h ^ static_cast<uint64_t>(ix));
  return Mix64(h ^ (static_cast<uint64_t>(iy) * 0xC2B2AE3D27D4EB4FULL));
}

enum : uint64_t { kCraterKind = 1, kRockKind = 2, kRoughnessKind = 3 };

// C2 smootherstep on [0, 1]. Below t = 1e-9 it is 0: a class at its cut-off
// spacing up to rounding (D / s = 1.5 + 1e-16) has weight 0, not 1e-47, so
// its level holds no feature.
inline double Smoother(double t) {
  if (t <= 1e-9) return 0.0;
  t = std::min(t, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

struct FeatureClass {
  double lo = 0, hi = 0;   // diameters [m]
  double cell = 0;         // cell side [m]
  double mean_count = 0;   // expected features per cell
  double footprint = 0;    // largest footprint radius [m]
  double mean_height = 0;  // expected mean height over the plane [m]
  double mean_albedo = 0;  // expected mean albedo-factor term (craters)
  double Weight(double s) const { return Smoother((lo / s - 1.5) / 1.5); }
};

struct Octave {
  double lambda = 0, inv_lambda = 0, amp = 0, cos_t = 1, sin_t = 0, ox = 0, oy = 0;
  uint64_t seed = 0;
  double Weight(double s) const { return Smoother((lambda / s - 2.0) / 2.0); }
};

// Integral of the normalised crater profile over the plane, in units of R^2:
// 2 pi int_0^4 g(r, tau) r dr (Simpson on the profile table's own steps).
double ProfileArea(double tau) {
  const int n = 800;
  const double rmax = 4.0, h = rmax / n;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double r = i * h;
    const double wgt = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    sum += wgt * CalcCraterProfileNormalized(r, tau) * r;
  }
  return 2.0 * kPi * sum * h / 3.0;
}

int64_t FloorDiv(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

struct TileKey {
  int level;
  int64_t ti, tj;
  bool operator==(const TileKey& o) const { return level == o.level && ti == o.ti && tj == o.tj; }
};
struct TileKeyHash {
  size_t operator()(const TileKey& k) const {
    return static_cast<size_t>(
        Mix64(Mix64(static_cast<uint64_t>(k.level) ^ (static_cast<uint64_t>(k.ti) << 8)) ^
              static_cast<uint64_t>(k.tj)));
  }
};

std::atomic<uint64_t> g_next_instance{1};

}  // namespace

struct WorldDetail::Impl {
  std::vector<FeatureClass> craters, rocks;
  std::vector<Octave> octaves;
  double tau_cap = 0.0;
  double rock_q = 0.0;
  uint64_t instance = 0;

  // Tile cache (LRU).
  using TilePtr = std::shared_ptr<const std::vector<float>>;
  struct Entry {
    TilePtr tile;
    std::list<TileKey>::iterator lru;
  };
  mutable std::mutex mutex;
  mutable std::unordered_map<TileKey, Entry, TileKeyHash> tiles;
  mutable std::list<TileKey> lru;  // most recent first
  mutable DetailCacheStats stats;
  size_t max_tiles = 1;
  // Levels from this one up hold no feature: their tiles are zero_tile.
  int first_empty_level = 0;
  TilePtr zero_tile;
};

namespace {

constexpr double kTileBytes =
    static_cast<double>((WorldDetail::kTile + 1) * (WorldDetail::kTile + 1)) * sizeof(float);

}  // namespace

WorldDetail::WorldDetail(const WorldDetailConfig& config)
    : cfg_(config),
      proj_(config.site_lat_rad, config.site_lon_rad),
      impl_(std::make_unique<Impl>()) {
  cfg_.Validate();
  Impl& m = *impl_;
  m.instance = g_next_instance.fetch_add(1);
  m.max_tiles = std::max<size_t>(4, static_cast<size_t>(cfg_.cache_mb * 1048576.0 / kTileBytes));
  const double f = cfg_.finest_m;

  // Craters.
  const CraterConfig& cc = cfg_.craters;
  m.tau_cap = cc.degradation == DegradationModel::kNone ? 0.0 : cc.tau_max;
  const double d_min = cc.d_min_m > 0 ? cc.d_min_m : 3.0 * f;
  if (cc.enabled && cc.sfd_k > 0 && cc.d_max_m > d_min) {
    // Area integral of the profile on a tau table, interpolated below.
    constexpr int kTau = 65;
    std::vector<double> area(kTau);
    for (int i = 0; i < kTau; ++i) area[i] = ProfileArea(0.5 * i / (kTau - 1));
    auto area_of = [&](double tau) {
      const double ft = std::clamp(tau / 0.5, 0.0, 1.0) * (kTau - 1);
      const int i0 = std::min(static_cast<int>(ft), kTau - 2);
      return area[i0] + (ft - i0) * (area[i0 + 1] - area[i0]);
    };
    const double ext = CalcCraterExtent(m.tau_cap);
    for (double lo = d_min; lo < cc.d_max_m * (1 - 1e-12); lo *= 2.0) {
      FeatureClass c;
      c.lo = lo;
      c.hi = std::min(2.0 * lo, cc.d_max_m);
      const double density = CalcExpectedCraterDensity(cc, c.lo, c.hi);
      if (!(density > 0)) continue;
      c.footprint = ext * 0.5 * c.hi;
      c.cell = std::max(2.0 * c.footprint, std::sqrt(4.0 / density));
      c.mean_count = density * c.cell * c.cell;
      // Mean height: density x E[depth R^2 area(tau)], midpoint quadrature over
      // the inverse-CDF variable of D and the uniform variable of tau.
      const double b = cc.sfd_exponent;
      const double pa = std::pow(c.lo, -b), pb = std::pow(c.hi, -b);
      double vol = 0.0, alb = 0.0;
      const int nu = 48, nv = 24;
      const WorldAlbedoConfig& al = cfg_.albedo;
      for (int iu = 0; iu < nu; ++iu) {
        const double D = std::pow(pa - (iu + 0.5) / nu * (pa - pb), -1.0 / b);
        const double R = 0.5 * D;
        for (int iv = 0; iv < nv; ++iv) {
          const double tau = CalcCraterTau(cc, D, (iv + 0.5) / nv);
          vol += CalcCraterDepth(D) * R * R * area_of(tau);
          // The albedo terms of CalcAlbedoFactors integrated over the plane:
          // pi R^2 (2.5 ejecta fresh^2 - 0.5 floor (1 - fresh)).
          const double fresh = m.tau_cap > 0 ? 1.0 - std::clamp(tau / m.tau_cap, 0.0, 1.0) : 1.0;
          alb += kPi * R * R * (2.5 * al.ejecta * fresh * fresh - 0.5 * al.floor * (1.0 - fresh));
        }
      }
      c.mean_height = density * vol / (nu * nv);
      c.mean_albedo = density * alb / (nu * nv);
      m.craters.push_back(c);
    }
  }

  // Rocks.
  const RockConfig& rc = cfg_.rocks;
  const double r_min = rc.d_min_m > 0 ? rc.d_min_m : 3.0 * f;
  if (rc.enabled && rc.k > 0 && rc.d_max_m > r_min) {
    m.rock_q = CalcRockQ(rc.k);
    const double shape = rc.shape == RockShape::kCone ? 1.0 / 3.0 : 2.0 / 3.0;
    for (double lo = r_min; lo < rc.d_max_m * (1 - 1e-12); lo *= 2.0) {
      FeatureClass c;
      c.lo = lo;
      c.hi = std::min(2.0 * lo, rc.d_max_m);
      const double density = CalcExpectedRockDensity(rc.k, c.lo, c.hi);
      if (!(density > 0)) continue;
      c.footprint = 0.5 * c.hi;
      c.cell = std::min(1e6, std::max(2.0 * c.hi, std::sqrt(4.0 / density)));
      c.mean_count = density * c.cell * c.cell;
      // n(D) vol(D) = k q c ratio D exp(-q D) (n from F = k exp(-q D), vol =
      // c pi R^2 H): Simpson over the class.
      const int n = 256;
      const double h = (c.hi - c.lo) / n;
      double sum = 0.0;
      for (int i = 0; i <= n; ++i) {
        const double D = c.lo + i * h;
        const double wgt = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
        sum += wgt * D * std::exp(-m.rock_q * D);
      }
      c.mean_height = rc.k * m.rock_q * shape * rc.height_ratio * sum * h / 3.0;
      m.rocks.push_back(c);
    }
  }

  // Roughness octaves: each one's parameters from (seed, i) alone.
  const RoughnessConfig& gc = cfg_.roughness;
  if (gc.enabled && gc.rms_m > 0) {
    const double lambda_min = gc.min_wavelength_m > 0 ? gc.min_wavelength_m : 4.0 * f;
    double sum_a2 = 0.0;
    for (int i = 0; i < 60; ++i) {
      const double lambda = gc.reference_scale_m / std::pow(2.0, i);
      if (lambda < lambda_min * (1 - 1e-12) && !m.octaves.empty()) break;
      Rng rng(CellKey(cfg_.seed, kRoughnessKind, i, 0, 0));
      Octave o;
      o.lambda = lambda;
      o.inv_lambda = 1.0 / lambda;
      o.amp = std::pow(lambda / gc.reference_scale_m, gc.hurst);
      const double th = rng.Uniform(0.0, 2.0 * kPi);
      o.cos_t = std::cos(th);
      o.sin_t = std::sin(th);
      o.ox = rng.Uniform(0.0, 1024.0);
      o.oy = rng.Uniform(0.0, 1024.0);
      o.seed = rng.NextU64();
      sum_a2 += o.amp * o.amp;
      m.octaves.push_back(o);
    }
    const double scale = gc.rms_m / (CalcGradientNoiseRms() * std::sqrt(sum_a2));
    for (auto& o : m.octaves) o.amp *= scale;
  }
  // The first level at which every class and octave has weight 0 (weights
  // fall with the spacing): its tiles and those of every coarser level are
  // zero, and are neither made nor cached.
  auto any_weight = [&](double sl) {
    for (const auto& c : m.craters) {
      if (c.Weight(sl) > 0.0) return true;
    }
    for (const auto& c : m.rocks) {
      if (c.Weight(sl) > 0.0) return true;
    }
    for (const auto& o : m.octaves) {
      if (o.Weight(sl) > 0.0) return true;
    }
    return false;
  };
  m.first_empty_level = 0;
  while (m.first_empty_level < kMaxLevel && any_weight(LevelSpacing(m.first_empty_level))) {
    ++m.first_empty_level;
  }
  m.zero_tile = std::make_shared<const std::vector<float>>((kTile + 1) * (kTile + 1), 0.0f);
  spdlog::debug(
      "terrain detail: {} crater classes, {} rock classes, {} fBm octaves, finest {} m, "
      "zero from level {} ({} m posts)",
      m.craters.size(), m.rocks.size(), m.octaves.size(), f, m.first_empty_level,
      LevelSpacing(m.first_empty_level));
}

WorldDetail::~WorldDetail() {
  const DetailCacheStats s = cache_stats();
  if (s.hits + s.misses > 0) {
    spdlog::info(
        "terrain detail cache: {} hits, {} misses, {} evictions, {} tiles ({:.1f} MB) "
        "resident of {:.0f} MB",
        s.hits, s.misses, s.evictions, s.tiles, s.resident_mb, cfg_.cache_mb);
  }
}

namespace {

void DrawCraters(const WorldDetailConfig& cfg, const FeatureClass& c, int k, int64_t ix, int64_t iy,
                 std::vector<Crater>* out) {
  const CraterConfig& cc = cfg.craters;
  Rng rng(CellKey(cfg.seed, kCraterKind, k, ix, iy));
  const int64_t n = rng.Poisson(c.mean_count);
  const double b = cc.sfd_exponent;
  const double pa = std::pow(c.lo, -b), pb = std::pow(c.hi, -b);
  for (int64_t i = 0; i < n; ++i) {
    Crater cr;
    cr.x_m = (static_cast<double>(ix) + rng.Uniform()) * c.cell;
    cr.y_m = (static_cast<double>(iy) + rng.Uniform()) * c.cell;
    cr.diameter_m = std::pow(pa - rng.Uniform() * (pa - pb), -1.0 / b);
    cr.tau = CalcCraterTau(cc, cr.diameter_m, rng.Uniform());
    cr.depth_m = CalcCraterDepth(cr.diameter_m);
    cr.rim_height_m = CalcCraterRimHeight(cr.diameter_m);
    out->push_back(cr);
  }
}

void DrawRocks(const WorldDetailConfig& cfg, double q, const FeatureClass& c, int k, int64_t ix,
               int64_t iy, std::vector<Rock>* out) {
  Rng rng(CellKey(cfg.seed, kRockKind, k, ix, iy));
  const int64_t n = rng.Poisson(c.mean_count);
  for (int64_t i = 0; i < n; ++i) {
    Rock rk;
    rk.x_m = (static_cast<double>(ix) + rng.Uniform()) * c.cell;
    rk.y_m = (static_cast<double>(iy) + rng.Uniform()) * c.cell;
    rk.diameter_m = DrawRockDiameter(&rng, c.lo, c.hi, q);
    rk.height_m = cfg.rocks.height_ratio * rk.diameter_m;
    out->push_back(rk);
  }
}

// Cells of a class whose features may reach [x_lo, x_hi] x [y_lo, y_hi].
struct CellRange {
  int64_t x0, x1, y0, y1;
};
CellRange CellsFor(const FeatureClass& c, double x_lo, double x_hi, double y_lo, double y_hi) {
  return {static_cast<int64_t>(std::floor((x_lo - c.footprint) / c.cell)),
          static_cast<int64_t>(std::floor((x_hi + c.footprint) / c.cell)),
          static_cast<int64_t>(std::floor((y_lo - c.footprint) / c.cell)),
          static_cast<int64_t>(std::floor((y_hi + c.footprint) / c.cell))};
}

// Posts i of x0 + i s within [lo, hi] grown by one post (the exact test is the
// caller's, on the post's own coordinate, so that a grid and a single point
// decide alike).
void PostRange(double lo, double hi, double x0, double s, int n, int* i0, int* i1) {
  *i0 = std::max(0, static_cast<int>(std::floor((lo - x0) / s)) - 1);
  *i1 = std::min(n - 1, static_cast<int>(std::ceil((hi - x0) / s)) + 1);
}

}  // namespace

std::vector<float> WorldDetail::Generate(double x0, double y0, double s, int cols, int rows) const {
  const Impl& m = *impl_;
  s = std::max(s, cfg_.finest_m);
  const size_t np = static_cast<size_t>(cols) * rows;
  std::vector<double> acc(np, 0.0);
  const double x1 = x0 + (cols - 1) * s, y1 = y0 + (rows - 1) * s;
  double offset = 0.0;

  std::vector<Crater> cell_craters;
  for (size_t k = 0; k < m.craters.size(); ++k) {
    const FeatureClass& c = m.craters[k];
    const double w = c.Weight(s);
    if (w <= 0.0) continue;
    offset += w * c.mean_height;
    const CellRange cr = CellsFor(c, x0, x1, y0, y1);
    for (int64_t iy = cr.y0; iy <= cr.y1; ++iy) {
      for (int64_t ix = cr.x0; ix <= cr.x1; ++ix) {
        cell_craters.clear();
        DrawCraters(cfg_, c, static_cast<int>(k), ix, iy, &cell_craters);
        for (const Crater& q : cell_craters) {
          const double R = 0.5 * q.diameter_m;
          const double ext = CalcCraterExtent(q.tau) * R;
          int c0, c1, r0, r1;
          PostRange(q.x_m - ext, q.x_m + ext, x0, s, cols, &c0, &c1);
          PostRange(q.y_m - ext, q.y_m + ext, y0, s, rows, &r0, &r1);
          if (c0 > c1 || r0 > r1) continue;
          const double inv_R = 1.0 / R;
          const double ext_r2 = (ext * inv_R) * (ext * inv_R);
          const double amp = w * q.depth_m;
          const CraterProfileLookup profile(q.tau);
          for (int r = r0; r <= r1; ++r) {
            const double dy = (y0 + r * s - q.y_m) * inv_R;
            double* row = &acc[static_cast<size_t>(r) * cols];
            for (int col = c0; col <= c1; ++col) {
              const double dx = (x0 + col * s - q.x_m) * inv_R;
              const double q2 = dx * dx + dy * dy;
              if (q2 >= ext_r2) continue;
              row[col] += amp * profile(std::sqrt(q2));
            }
          }
        }
      }
    }
  }

  // fBm.
  std::vector<const Octave*> active;
  std::vector<double> oct_w;
  for (const Octave& o : m.octaves) {
    const double w = o.Weight(s);
    if (w <= 0.0) continue;
    active.push_back(&o);
    oct_w.push_back(w * o.amp);
  }
  if (!active.empty()) {
    // Octave by octave along a row, each post's sum in octave order (as a
    // single post would add them).
    std::vector<double> us(cols), vs(cols), noise(cols), h(cols);
    for (int r = 0; r < rows; ++r) {
      const double y = y0 + r * s;
      std::fill(h.begin(), h.end(), 0.0);
      for (size_t i = 0; i < active.size(); ++i) {
        const Octave& o = *active[i];
        for (int col = 0; col < cols; ++col) {
          const double x = x0 + col * s;
          us[col] = (o.cos_t * x - o.sin_t * y) * o.inv_lambda + o.ox;
          vs[col] = (o.sin_t * x + o.cos_t * y) * o.inv_lambda + o.oy;
        }
        CalcGradientNoiseRow(o.seed, us.data(), vs.data(), cols, noise.data());
        for (int col = 0; col < cols; ++col) h[col] += oct_w[i] * noise[col];
      }
      double* row = &acc[static_cast<size_t>(r) * cols];
      for (int col = 0; col < cols; ++col) row[col] += h[col];
    }
  }

  // Rocks: the tallest bump wins.
  bool any_rock = false;
  std::vector<double> bump;
  std::vector<Rock> cell_rocks;
  const bool cone = cfg_.rocks.shape == RockShape::kCone;
  for (size_t k = 0; k < m.rocks.size(); ++k) {
    const FeatureClass& c = m.rocks[k];
    const double w = c.Weight(s);
    if (w <= 0.0) continue;
    if (!any_rock) bump.assign(np, 0.0);
    any_rock = true;
    offset += w * c.mean_height;
    const CellRange cr = CellsFor(c, x0, x1, y0, y1);
    for (int64_t iy = cr.y0; iy <= cr.y1; ++iy) {
      for (int64_t ix = cr.x0; ix <= cr.x1; ++ix) {
        cell_rocks.clear();
        DrawRocks(cfg_, m.rock_q, c, static_cast<int>(k), ix, iy, &cell_rocks);
        for (const Rock& rk : cell_rocks) {
          const double R = 0.5 * rk.diameter_m;
          int c0, c1, r0, r1;
          PostRange(rk.x_m - R, rk.x_m + R, x0, s, cols, &c0, &c1);
          PostRange(rk.y_m - R, rk.y_m + R, y0, s, rows, &r0, &r1);
          const double H = w * rk.height_m;
          for (int r = r0; r <= r1; ++r) {
            const double dy = (y0 + r * s - rk.y_m) / R;
            for (int col = c0; col <= c1; ++col) {
              const double dx = (x0 + col * s - rk.x_m) / R;
              const double q2 = dx * dx + dy * dy;
              if (q2 >= 1.0) continue;
              const double b = cone ? H * (1.0 - std::sqrt(q2)) : H * std::sqrt(1.0 - q2);
              double& dst = bump[static_cast<size_t>(r) * cols + col];
              dst = std::max(dst, b);
            }
          }
        }
      }
    }
  }

  std::vector<float> out(np);
  for (size_t i = 0; i < np; ++i) {
    const double h = any_rock ? acc[i] + bump[i] : acc[i];
    out[i] = static_cast<float>(h - offset);
  }
  return out;
}

double WorldDetail::CalcExact(double x, double y, double s) const {
  return Generate(x, y, s, 1, 1)[0];
}

int WorldDetail::LevelFor(double s) const {
  if (!(s > cfg_.finest_m)) return 0;
  return std::min(kMaxLevel, static_cast<int>(std::floor(std::log2(s / cfg_.finest_m) + 1e-9)));
}

bool WorldDetail::IsEmptyLevel(int level) const { return level >= impl_->first_empty_level; }

double WorldDetail::LevelSpacing(int level) const { return std::ldexp(cfg_.finest_m, level); }

std::shared_ptr<const std::vector<float>> WorldDetail::Tile(int level, int64_t ti,
                                                            int64_t tj) const {
  Impl& m = *impl_;
  if (level >= m.first_empty_level) return m.zero_tile;
  const TileKey key{level, ti, tj};
  {
    const std::lock_guard lock(m.mutex);
    const auto it = m.tiles.find(key);
    if (it != m.tiles.end()) {
      ++m.stats.hits;
      m.lru.splice(m.lru.begin(), m.lru, it->second.lru);
      return it->second.tile;
    }
    ++m.stats.misses;
  }
  // Generated outside the lock (two threads may make the same tile: same bytes).
  const double s = LevelSpacing(level);
  auto tile = std::make_shared<const std::vector<float>>(
      Generate(static_cast<double>(ti) * kTile * s, static_cast<double>(tj) * kTile * s, s,
               kTile + 1, kTile + 1));
  const std::lock_guard lock(m.mutex);
  const auto it = m.tiles.find(key);
  if (it != m.tiles.end()) return it->second.tile;
  m.lru.push_front(key);
  m.tiles.emplace(key, Impl::Entry{tile, m.lru.begin()});
  while (m.tiles.size() > m.max_tiles) {
    m.tiles.erase(m.lru.back());
    m.lru.pop_back();
    ++m.stats.evictions;
  }
  return tile;
}

int WorldDetail::PrefetchTiles(int level, const std::vector<std::pair<int64_t, int64_t>>& tiles,
                               int threads) const {
  Impl& m = *impl_;
  if (level >= m.first_empty_level) return 0;
  std::vector<std::pair<int64_t, int64_t>> missing;
  {
    const std::lock_guard lock(m.mutex);
    if (tiles.size() > m.max_tiles / 2) return 0;
    for (const auto& [ti, tj] : tiles) {
      if (m.tiles.find(TileKey{level, ti, tj}) == m.tiles.end()) missing.emplace_back(ti, tj);
    }
  }
  ParallelFor(static_cast<int>(missing.size()), std::max(1, threads),
              [&](int i) { Tile(level, missing[i].first, missing[i].second); });
  return static_cast<int>(missing.size());
}

double WorldDetail::CalcCached(double x, double y, double s) const {
  const int level = LevelFor(s);
  if (level >= impl_->first_empty_level) return 0.0;  // what the level's tile holds
  const double sl = LevelSpacing(level);
  const double gx = x / sl, gy = y / sl;
  const double fx0 = std::floor(gx), fy0 = std::floor(gy);
  const auto ix = static_cast<int64_t>(fx0), iy = static_cast<int64_t>(fy0);
  const int64_t ti = FloorDiv(ix, kTile), tj = FloorDiv(iy, kTile);
  // The last tile this thread read, kept without the cache's lock.
  struct Memo {
    uint64_t instance = 0;
    int level = -1;
    int64_t ti = 0, tj = 0;
    std::shared_ptr<const std::vector<float>> tile;
  };
  thread_local Memo memo;
  if (memo.instance != impl_->instance || memo.level != level || memo.ti != ti || memo.tj != tj) {
    memo.tile = Tile(level, ti, tj);
    memo.instance = impl_->instance;
    memo.level = level;
    memo.ti = ti;
    memo.tj = tj;
  }
  const std::vector<float>& t = *memo.tile;
  const int c = static_cast<int>(ix - ti * kTile), r = static_cast<int>(iy - tj * kTile);
  const double fx = gx - fx0, fy = gy - fy0;
  const size_t n = kTile + 1;
  const size_t i00 = static_cast<size_t>(r) * n + c;
  const double h0 = t[i00] + fx * (t[i00 + 1] - t[i00]);
  const double h1 = t[i00 + n] + fx * (t[i00 + n + 1] - t[i00 + n]);
  return h0 + fy * (h1 - h0);
}

bool WorldDetail::InCoverage(double x, double y) const { return EdgeDistance(x, y) >= 0.0; }

double WorldDetail::EdgeDistance(double x, double y) const {
  return std::min(0.5 * cfg_.size_east_m - std::abs(x - cfg_.center_east_m),
                  0.5 * cfg_.size_north_m - std::abs(y - cfg_.center_north_m));
}

namespace {

// The features of every class whose centres lie in the box, of diameter >= d_min.
template <typename Feature, typename Draw>
std::vector<Feature> FeaturesIn(const std::vector<FeatureClass>& classes, double x_min,
                                double x_max, double y_min, double y_max, double d_min,
                                const Draw& draw) {
  std::vector<Feature> out, cell;
  for (size_t k = 0; k < classes.size(); ++k) {
    const FeatureClass& c = classes[k];
    if (c.hi < d_min) continue;
    const auto x0 = static_cast<int64_t>(std::floor(x_min / c.cell));
    const auto x1 = static_cast<int64_t>(std::floor(x_max / c.cell));
    const auto y0 = static_cast<int64_t>(std::floor(y_min / c.cell));
    const auto y1 = static_cast<int64_t>(std::floor(y_max / c.cell));
    for (int64_t iy = y0; iy <= y1; ++iy) {
      for (int64_t ix = x0; ix <= x1; ++ix) {
        cell.clear();
        draw(c, static_cast<int>(k), ix, iy, &cell);
        for (const Feature& q : cell) {
          if (q.diameter_m >= d_min && q.x_m >= x_min && q.x_m < x_max && q.y_m >= y_min &&
              q.y_m < y_max) {
            out.push_back(q);
          }
        }
      }
    }
  }
  return out;
}

}  // namespace

std::vector<Crater> WorldDetail::CratersIn(double x_min, double x_max, double y_min, double y_max,
                                           double d_min) const {
  return FeaturesIn<Crater>(
      impl_->craters, x_min, x_max, y_min, y_max, d_min,
      [&](const FeatureClass& c, int k, int64_t ix, int64_t iy, std::vector<Crater>* out) {
        DrawCraters(cfg_, c, k, ix, iy, out);
      });
}

std::vector<Rock> WorldDetail::RocksIn(double x_min, double x_max, double y_min, double y_max,
                                       double d_min) const {
  return FeaturesIn<Rock>(
      impl_->rocks, x_min, x_max, y_min, y_max, d_min,
      [&](const FeatureClass& c, int k, int64_t ix, int64_t iy, std::vector<Rock>* out) {
        DrawRocks(cfg_, impl_->rock_q, c, k, ix, iy, out);
      });
}

void WorldDetail::CalcAlbedoFactors(const Eigen::Matrix<double, 2, 3>& xy_of_grid, int cols,
                                    int rows, double spacing_m, float* out) const {
  if (cols <= 0 || rows <= 0) return;
  const WorldAlbedoConfig& a = cfg_.albedo;
  const Eigen::Matrix2d A = xy_of_grid.leftCols<2>();
  const Eigen::Vector2d b = xy_of_grid.col(2);
  const Eigen::Matrix2d A_inv = A.inverse();
  auto xy = [&](double c, double r) -> Eigen::Vector2d { return A * Eigen::Vector2d(c, r) + b; };
  std::vector<double> f(static_cast<size_t>(cols) * rows, 0.0);
  // Regional: three octaves of the gradient noise (its own stream of the
  // seed), normalised to unit RMS.
  const uint64_t seed = Mix64(cfg_.seed ^ 0xA1BED0A1BED0ULL);
  const double rms = CalcGradientNoiseRms() * std::sqrt(1.0 + 0.25 + 0.0625);
  std::vector<double> x(cols), y(cols), n(cols);
  for (int r = 0; r < rows; ++r) {
    for (int o = 0; o < 3; ++o) {
      const double l = a.regional_scale_m / (1 << o), amp = 1.0 / (1 << o);
      for (int c = 0; c < cols; ++c) {
        const Eigen::Vector2d p = xy(c, r);
        x[c] = p.x() / l;
        y[c] = p.y() / l;
      }
      CalcGradientNoiseRow(seed + static_cast<uint64_t>(o), x.data(), y.data(), cols, n.data());
      for (int c = 0; c < cols; ++c)
        f[static_cast<size_t>(r) * cols + c] += a.regional * amp * n[c] / rms;
    }
  }
  // Craters (at least 2 posts across): bright ejecta out to 3 radii, fading
  // as the crater degrades; a floor darkening as it does.
  Eigen::Vector2d lo = xy(0, 0), hi = lo;
  for (const Eigen::Vector2d& p : {xy(cols - 1, 0), xy(0, rows - 1), xy(cols - 1, rows - 1)}) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Whole size classes from 2 posts up, each less its expected mean, so that
  // the field keeps its mean at every spacing (as the heights do). Class by
  // class, each from the box its own ejecta can reach (1.5 of its largest
  // diameter): small craters are not drawn kilometres around the grid.
  const double grid_per_m = 1.0 / std::sqrt(std::abs(A.determinant()));
  const double cap = impl_->tau_cap;
  const std::vector<FeatureClass>& classes = impl_->craters;
  for (size_t k = 0; k < classes.size(); ++k) {
    const FeatureClass& cl = classes[k];
    if (cl.lo < 2.0 * spacing_m) continue;
    for (double& v : f) v -= cl.mean_albedo;
    const double reach = 1.5 * cl.hi;
    const bool last = k + 1 == classes.size();
    for (const Crater& q :
         CratersIn(lo.x() - reach, hi.x() + reach, lo.y() - reach, hi.y() + reach, cl.lo)) {
      if (q.diameter_m < cl.lo || (q.diameter_m >= cl.hi && !last)) continue;
      const double R = 0.5 * q.diameter_m;
      const Eigen::Vector2d g = A_inv * (Eigen::Vector2d(q.x_m, q.y_m) - b);
      const double reach_px = 3.0 * R * grid_per_m + 1.0;
      const int c0 = std::max(0, static_cast<int>(std::floor(g.x() - reach_px)));
      const int c1 = std::min(cols - 1, static_cast<int>(std::ceil(g.x() + reach_px)));
      const int r0 = std::max(0, static_cast<int>(std::floor(g.y() - reach_px)));
      const int r1 = std::min(rows - 1, static_cast<int>(std::ceil(g.y() + reach_px)));
      // Freshness 1 (tau 0) to 0 (the most degraded, tau_max).
      const double fresh = cap > 0 ? 1.0 - std::clamp(q.tau / cap, 0.0, 1.0) : 1.0;
      for (int r = r0; r <= r1; ++r) {
        for (int c = c0; c <= c1; ++c) {
          const double d = (xy(c, r) - Eigen::Vector2d(q.x_m, q.y_m)).norm() / R;
          double& v = f[static_cast<size_t>(r) * cols + c];
          if (d < 1.0) {
            v += 0.5 * a.ejecta * fresh * fresh - a.floor * (1.0 - fresh) * (1.0 - d * d);
          } else if (d < 3.0) {
            const double t = 1.0 - 0.5 * (d - 1.0);
            v += a.ejecta * fresh * fresh * t * t;
          }
        }
      }
    }
  }
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector2d p = xy(c, r);
      const size_t k = static_cast<size_t>(r) * cols + c;
      out[k] = InCoverage(p.x(), p.y())
                   ? static_cast<float>(1.0 + std::clamp(f[k], -a.clamp, a.clamp))
                   : 1.0f;
    }
  }
}

DetailCacheStats WorldDetail::cache_stats() const {
  const std::lock_guard lock(impl_->mutex);
  DetailCacheStats s = impl_->stats;
  s.tiles = static_cast<int64_t>(impl_->tiles.size());
  s.resident_mb = static_cast<double>(s.tiles) * kTileBytes / 1048576.0;
  return s;
}

int WorldDetail::num_crater_classes() const { return static_cast<int>(impl_->craters.size()); }
double WorldDetail::crater_class_mean(int k) const { return impl_->craters.at(k).mean_height; }

// ---------------------------------------------------------------- TerrainSource

WorldDetailTerrain::WorldDetailTerrain(const WorldDetailConfig& config) : detail_(config) {
  const WorldDetailConfig& c = detail_.config();
  const SiteProjection& p = detail_.projection();
  // The lat/lon box of the rectangle: its edge sampled densely; a pole inside
  // it makes the box a polar cap.
  double lat_lo = kPi, lat_hi = -kPi, dl_lo = kPi, dl_hi = -kPi;
  const int n = 512;
  const double hw = 0.5 * c.size_east_m, hh = 0.5 * c.size_north_m;
  for (int side = 0; side < 4; ++side) {
    for (int i = 0; i <= n; ++i) {
      const double t = -1.0 + 2.0 * i / n;
      const double x = c.center_east_m + (side < 2 ? t * hw : (side == 2 ? -hw : hw));
      const double y = c.center_north_m + (side < 2 ? (side == 0 ? -hh : hh) : t * hh);
      double lat = 0, lon = 0;
      p.Inverse(x, y, &lat, &lon);
      lat_lo = std::min(lat_lo, lat);
      lat_hi = std::max(lat_hi, lat);
      const double dl = WrapLongitude(lon - c.site_lon_rad);
      dl_lo = std::min(dl_lo, dl);
      dl_hi = std::max(dl_hi, dl);
    }
  }
  const double pad = 1e-6;
  bounds_.global = false;
  bounds_.lat_min_rad = std::max(-kPi / 2, lat_lo - pad);
  bounds_.lat_max_rad = std::min(kPi / 2, lat_hi + pad);
  bounds_.lon_min_rad = WrapLongitude(c.site_lon_rad + dl_lo - pad);
  bounds_.lon_max_rad = WrapLongitude(c.site_lon_rad + dl_hi + pad);
  for (const double pole : {kPi / 2, -kPi / 2}) {
    const Eigen::Vector2d q = p.Forward(pole, 0.0);
    if (detail_.InCoverage(q.x(), q.y())) {
      (pole > 0 ? bounds_.lat_max_rad : bounds_.lat_min_rad) = pole;
      bounds_.lon_min_rad = -kPi;
      bounds_.lon_max_rad = kPi;
    }
  }
  if (dl_hi - dl_lo > 1.9 * kPi) {
    bounds_.lon_min_rad = -kPi;
    bounds_.lon_max_rad = kPi;
  }
}

WorldDetailTerrain::~WorldDetailTerrain() = default;

double WorldDetailTerrain::CalcHeight(double lat, double lon) const {
  return CalcHeightAt(lat, lon, 0.0);
}

double WorldDetailTerrain::CalcHeightAt(double lat, double lon, double spacing_m) const {
  const Eigen::Vector2d q = detail_.projection().Forward(lat, lon);
  if (!detail_.InCoverage(q.x(), q.y())) return std::numeric_limits<double>::quiet_NaN();
  return detail_.CalcCached(q.x(), q.y(), spacing_m);
}

void WorldDetailTerrain::PrefetchGrid(const GeoGrid& g, double spacing_m, int threads) const {
  if (g.rows < 1 || g.cols < 1) return;
  const int level = detail_.LevelFor(spacing_m);
  if (detail_.IsEmptyLevel(level)) return;
  const double sl = detail_.LevelSpacing(level);
  constexpr int kStride = 32;
  std::vector<std::pair<int64_t, int64_t>> tiles;
  auto visit = [&](int r, int c) {
    const Eigen::Vector2d q =
        detail_.projection().Forward(g.lat_of_row(r), WrapLongitude(g.lon_of_col(c)));
    if (!detail_.InCoverage(q.x(), q.y())) return;
    // As CalcCached finds the tile of a point.
    tiles.emplace_back(FloorDiv(static_cast<int64_t>(std::floor(q.x() / sl)), WorldDetail::kTile),
                       FloorDiv(static_cast<int64_t>(std::floor(q.y() / sl)), WorldDetail::kTile));
  };
  for (int r = 0;; r = std::min(r + kStride, g.rows - 1)) {
    for (int c = 0;; c = std::min(c + kStride, g.cols - 1)) {
      visit(r, c);
      if (c == g.cols - 1) break;
    }
    if (r == g.rows - 1) break;
  }
  std::sort(tiles.begin(), tiles.end());
  tiles.erase(std::unique(tiles.begin(), tiles.end()), tiles.end());
  detail_.PrefetchTiles(level, tiles, threads);
}

bool WorldDetailTerrain::Covers(double lat, double lon) const {
  const Eigen::Vector2d q = detail_.projection().Forward(lat, lon);
  return detail_.InCoverage(q.x(), q.y());
}

double WorldDetailTerrain::CalcEdgeDistance_m(double lat, double lon) const {
  const Eigen::Vector2d q = detail_.projection().Forward(lat, lon);
  return detail_.EdgeDistance(q.x(), q.y());
}

std::string WorldDetailTerrain::description() const {
  const WorldDetailConfig& c = detail_.config();
  return fmt::format(
      "procedural detail {:.3g} x {:.3g} km about ({:.4f}, {:.4f}) deg, finest {} m, "
      "seed {}",
      c.size_east_m / 1e3, c.size_north_m / 1e3, c.site_lat_rad * kRadToDeg,
      c.site_lon_rad * kRadToDeg, c.finest_m, c.seed);
}

}  // namespace trnsim
