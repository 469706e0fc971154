#include "render/embree_scene.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <span>
#include <stdexcept>
#include <thread>

#include "core/errors.h"
#include "core/threads.h"
#include "env/terrain_stack.h"

namespace trnsim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTwoPi = 2.0 * kPi;

double WrapTwoPi(double x) {
  double y = std::fmod(x, kTwoPi);
  if (y < 0) y += kTwoPi;
  return y;
}

// Lat/lon box spanned by a layer's posts.
struct LayerBox {
  double lat_lo, lat_hi, lon_lo, lon_span;
  bool Contains(double lat, double lon) const {
    if (lat < lat_lo || lat > lat_hi) return false;
    return WrapTwoPi(lon - lon_lo) <= lon_span;
  }
  bool Intersects(const LayerBox& o) const {
    if (o.lat_hi < lat_lo || o.lat_lo > lat_hi) return false;
    if (lon_span >= kTwoPi || o.lon_span >= kTwoPi) return true;
    const double d1 = WrapTwoPi(o.lon_lo - lon_lo);
    const double d2 = WrapTwoPi(lon_lo - o.lon_lo);
    return d1 <= lon_span || d2 <= o.lon_span;
  }
};

LayerBox BoxOfGrid(const GeoGrid& g) {
  const double la = g.lat_of_row(0), lb = g.lat_of_row(g.rows - 1);
  return {std::min(la, lb), std::max(la, lb), g.lon0_rad, (g.cols - 1) * g.dlon_rad};
}

// A rectangle of cells [r0, r1) x [c0, c1).
struct CellRect {
  int r0, r1, c0, c1;
  bool empty() const { return r0 >= r1 || c0 >= c1; }
};

std::vector<CellRect> Subtract(const std::vector<CellRect>& rects, const CellRect& h) {
  std::vector<CellRect> out;
  for (const CellRect& a : rects) {
    const int r0 = std::max(a.r0, h.r0), r1 = std::min(a.r1, h.r1);
    const int c0 = std::max(a.c0, h.c0), c1 = std::min(a.c1, h.c1);
    if (r0 >= r1 || c0 >= c1) {
      out.push_back(a);
      continue;
    }
    const CellRect parts[4] = {
        {a.r0, r0, a.c0, a.c1}, {r1, a.r1, a.c0, a.c1}, {r0, r1, a.c0, c0}, {r0, r1, c1, a.c1}};
    for (const CellRect& p : parts) {
      if (!p.empty()) out.push_back(p);
    }
  }
  return out;
}

struct Layer {
  SceneLayer spec;
  int rows = 0, cols = 0;
  std::vector<double> h;  // rows * cols, NaN = no data
  std::vector<double> cos_lat, sin_lat, n_lat;
  std::vector<double> cos_lon, sin_lon;
  std::vector<uint8_t> hole;  // (rows-1) * (cols-1)
  bool geodetic_patch = false;
  bool wraps = false;  // columns span 360 deg (first and last columns coincide)
  LayerBox box{};

  size_t idx(int r, int c) const { return static_cast<size_t>(r) * cols + c; }
  bool IsHole(int r, int c) const { return hole[static_cast<size_t>(r) * (cols - 1) + c] != 0; }
  Eigen::Vector3d Vertex(int r, int c, double e2) const {
    const double hh = h[idx(r, c)];
    const double nh = n_lat[r] + hh;
    return {nh * cos_lat[r] * cos_lon[c], nh * cos_lat[r] * sin_lon[c],
            (n_lat[r] * (1.0 - e2) + hh) * sin_lat[r]};
  }
};

struct Tile {
  int layer = 0;
  int r0 = 0, c0 = 0;           // first post
  int nr = 0, nc = 0;           // posts
  std::vector<LayerBox> finer;  // finer layers' boxes overlapping this tile
  bool has_holes = false;
  const Layer* layer_ptr = nullptr;
};

// Unit outward normals of a tile's posts for shading (nr * nc, NaN next to a
// hole), computed on the first shading request that hits the tile: a frame
// touches only the tiles it sees. `ready` makes the fast path one acquire load.
struct TileNormals {
  std::atomic<bool> ready{false};
  std::mutex mutex;
  std::vector<Eigen::Vector3f> normals;
};

// Intersection filter: rejects hits in hole cells and coarse hits inside a
// finer layer's coverage (Embree calls it only for tiles that need it).
void TileFilter(const RTCFilterFunctionNArguments* args) {
  const Tile& tile = *static_cast<const Tile*>(args->geometryUserPtr);
  const Layer& L = *tile.layer_ptr;
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const double u = RTCHitN_u(args->hit, args->N, i);
    const double v = RTCHitN_v(args->hit, args->N, i);
    const double cc = tile.c0 + u * (tile.nc - 1);
    const double rr = tile.r0 + v * (tile.nr - 1);
    if (tile.has_holes) {
      const int c = std::clamp(static_cast<int>(cc), tile.c0, tile.c0 + tile.nc - 2);
      const int r = std::clamp(static_cast<int>(rr), tile.r0, tile.r0 + tile.nr - 2);
      if (L.IsHole(r, c)) {
        args->valid[i] = 0;
        continue;
      }
    }
    if (!tile.finer.empty()) {
      const double lat = L.spec.grid.lat_of_row(rr);
      const double lon = L.spec.grid.lon_of_col(cc);
      for (const LayerBox& b : tile.finer) {
        if (b.Contains(lat, lon)) {
          args->valid[i] = 0;
          break;
        }
      }
    }
  }
}

bool MemoryMonitor(void* ptr, ssize_t bytes, bool /*post*/) {
  auto* counters = static_cast<std::atomic<int64_t>*>(ptr);
  const int64_t now = counters[0].fetch_add(bytes) + bytes;
  int64_t peak = counters[1].load();
  while (now > peak && !counters[1].compare_exchange_weak(peak, now)) {
  }
  return true;
}

void ErrorCallback(void* /*user*/, RTCError code, const char* message) {
  spdlog::error("embree error {}: {}", static_cast<int>(code), message ? message : "");
}

// Solves A x = b for a 3x3 system by Cramer's rule; false when singular.
bool Solve3(const Eigen::Vector3d& c0, const Eigen::Vector3d& c1, const Eigen::Vector3d& c2,
            const Eigen::Vector3d& b, Eigen::Vector3d* x) {
  const Eigen::Vector3d c12 = c1.cross(c2);
  const double det = c0.dot(c12);
  if (!(std::abs(det) > 1e-300)) return false;
  const double inv = 1.0 / det;
  (*x)[0] = b.dot(c12) * inv;
  (*x)[1] = c0.dot(b.cross(c2)) * inv;
  (*x)[2] = c0.dot(c1.cross(b)) * inv;
  return true;
}

}  // namespace

std::string SurfaceModelToString(SurfaceModel model) {
  return model == SurfaceModel::kBilinear ? "bilinear" : "triangles";
}

SurfaceModel StringToSurfaceModel(std::string_view name) {
  if (name == "bilinear") return SurfaceModel::kBilinear;
  if (name == "triangles") return SurfaceModel::kTriangles;
  throw ConfigError("", 0, "surface",
                    "unknown surface model '" + std::string(name) + "' (bilinear, triangles)");
}

EmbreeSceneConfig LoadEmbreeSceneConfig(const ConfigNode& node) {
  EmbreeSceneConfig c;
  node.Read("robust", &c.robust);
  node.Read("tile_cells", &c.tile_cells);
  node.CheckRange("tile_cells", c.tile_cells, 1, 32766);
  std::string surface = SurfaceModelToString(c.surface);
  node.Read("surface", &surface);
  try {
    c.surface = StringToSurfaceModel(surface);
  } catch (const ConfigError& e) {
    node.Fail("surface", e.message());
  }
  node.Read("refine_tolerance_m", &c.refine_tolerance_m);
  node.CheckRange("refine_tolerance_m", c.refine_tolerance_m, 0.0, 10.0);
  node.Read("geodetic_patch_min_spacing_m", &c.geodetic_patch_min_spacing_m);
  node.CheckPositive("geodetic_patch_min_spacing_m", c.geodetic_patch_min_spacing_m);
  node.Read("num_threads", &c.num_threads);
  node.CheckRange("num_threads", c.num_threads, 1, 256);
  node.Read("max_posts", &c.max_posts);
  node.CheckRange("max_posts", static_cast<double>(c.max_posts), 4, 1e10);
  node.Finish();
  return c;
}

namespace {

// A grid over a lat/lon box with posts about res_m apart, coarsened until it
// has at most max_posts posts.
GeoGrid GridOverBox(const GeoBox& b, double res_m, int64_t max_posts) {
  const double r_moon = Ellipsoid::Moon().a();
  double lon_span = b.lon_max_rad - b.lon_min_rad;
  if (lon_span <= 0) lon_span += kTwoPi;
  const double lat_span = b.lat_max_rad - b.lat_min_rad;
  const double coslat = std::max(std::cos(0.5 * (b.lat_min_rad + b.lat_max_rad)), 1e-3);
  auto posts = [&](double r) {
    return (std::ceil(lat_span * r_moon / r) + 1) * (std::ceil(lon_span * r_moon * coslat / r) + 1);
  };
  while (posts(res_m) > static_cast<double>(max_posts)) res_m *= 1.25;
  GeoGrid g;
  g.rows = std::max(2, static_cast<int>(std::ceil(lat_span * r_moon / res_m)) + 1);
  g.cols = std::max(2, static_cast<int>(std::ceil(lon_span * r_moon * coslat / res_m)) + 1);
  g.lat0_rad = b.lat_max_rad;
  g.dlat_rad = -lat_span / (g.rows - 1);
  g.lon0_rad = b.lon_min_rad;
  g.dlon_rad = lon_span / (g.cols - 1);
  return g;
}

GeoGrid GlobalGrid(double spacing_deg) {
  GeoGrid g;
  g.rows = static_cast<int>(std::lround(180.0 / spacing_deg)) + 1;
  g.cols = static_cast<int>(std::lround(360.0 / spacing_deg)) + 1;
  g.lat0_rad = kPi / 2;
  g.dlat_rad = -kPi / (g.rows - 1);
  g.lon0_rad = -kPi;
  g.dlon_rad = kTwoPi / (g.cols - 1);
  return g;
}

double GridSpacing_m(const GeoGrid& g) {
  const double lat_mid = g.lat_of_row(0.5 * (g.rows - 1));
  return std::max(std::abs(g.dlat_rad), g.dlon_rad * std::cos(lat_mid)) * Ellipsoid::Moon().a();
}

// The layer for one source: its own raster's posts when it has a regional
// raster on geodetic posts (a wrapping raster gets the seam column repeated),
// else a grid over its bounds (global: global_spacing_deg).
SceneLayer LayerForSource(const TerrainSource& src, const std::string& name,
                          double global_spacing_deg, int64_t max_posts) {
  const GeoBox b = src.bounds();
  if (const GeoRaster* r = src.ellipsoidal_raster()) {
    GeoGrid g = r->grid();
    if (r->wraps_longitude()) g.cols += 1;  // close the seam
    if (!b.global && static_cast<int64_t>(g.rows) * g.cols <= max_posts) return {name, g, 0};
  }
  if (b.global) return {name, GlobalGrid(global_spacing_deg), 0};
  return {name, GridOverBox(b, src.resolution_m(), max_posts), 0};
}

}  // namespace

GeoGrid MakeLocalLayerGrid(const LandingFrame& site, const LocalLayerSpec& s) {
  const double width = 2.0 * s.half_width_m;
  // Square cells of spacing_m at the site (meridian radius M for latitude,
  // N cos(lat) for longitude, as env/geo_raster.h's MakeLocalGrid); odd post
  // counts put a post on the site.
  const Ellipsoid& ell = Ellipsoid::Moon();
  const double sl = std::sin(site.lat_rad());
  const double w = 1.0 - ell.e2() * sl * sl;
  const double n_rad = ell.a() / std::sqrt(w);
  const double m_rad = ell.a() * (1.0 - ell.e2()) / (w * std::sqrt(w));
  GeoGrid g;
  g.rows = (std::max(2, static_cast<int>(std::lround(width / s.spacing_m))) + 1) | 1;
  g.cols = g.rows;
  g.dlat_rad = -s.spacing_m / m_rad;
  g.dlon_rad = s.spacing_m / (n_rad * std::max(std::cos(site.lat_rad()), 1e-6));
  g.lat0_rad = site.lat_rad() - 0.5 * (g.rows - 1) * g.dlat_rad;
  g.lon0_rad = site.lon_rad() - 0.5 * (g.cols - 1) * g.dlon_rad;
  return g;
}

std::vector<SceneLayer> PlanSceneLayers(const TerrainSource& terrain, const LandingFrame& site,
                                        const std::vector<LocalLayerSpec>& local_layers,
                                        double global_spacing_deg, int64_t max_posts_per_layer,
                                        int64_t max_posts_local_layer) {
  if (max_posts_local_layer <= 0) max_posts_local_layer = max_posts_per_layer;
  std::vector<SceneLayer> layers;
  const GeoBox b = terrain.bounds();
  if (const auto* stack = dynamic_cast<const TerrainStack*>(&terrain)) {
    // Native posts of every layer of the stack (base first); the stack's own
    // blended heights are sampled at them.
    const std::vector<TerrainLayerInfo> infos = stack->CalcLayerInfo();
    for (size_t i = 0; i < infos.size(); ++i) {
      layers.push_back(LayerForSource(*infos[i].source,
                                      i == 0 ? "base" : "stack_" + std::to_string(i),
                                      global_spacing_deg, max_posts_per_layer));
    }
  } else {
    layers.push_back(LayerForSource(terrain, b.global ? "global" : "regional", global_spacing_deg,
                                    max_posts_per_layer));
  }
  for (const LocalLayerSpec& s : local_layers) {
    GeoGrid g = MakeLocalLayerGrid(site, s);
    if (!b.global) {
      // Clip to the terrain's coverage.
      const double lat_n = std::min(g.lat0_rad, b.lat_max_rad);
      const double lat_s = std::max(g.lat_of_row(g.rows - 1), b.lat_min_rad);
      const double lon_w = std::max(g.lon0_rad, b.lon_min_rad);
      const double lon_e = std::min(g.lon_of_col(g.cols - 1), b.lon_max_rad);
      if (!(lat_n > lat_s) || !(lon_e > lon_w)) continue;
      const int r0 = static_cast<int>(std::ceil((lat_n - g.lat0_rad) / g.dlat_rad - 1e-9));
      const int r1 = static_cast<int>(std::floor((lat_s - g.lat0_rad) / g.dlat_rad + 1e-9));
      const int c0 = static_cast<int>(std::ceil((lon_w - g.lon0_rad) / g.dlon_rad - 1e-9));
      const int c1 = static_cast<int>(std::floor((lon_e - g.lon0_rad) / g.dlon_rad + 1e-9));
      if (r1 - r0 < 1 || c1 - c0 < 1) continue;
      g.lat0_rad = g.lat_of_row(r0);
      g.lon0_rad = g.lon_of_col(c0);
      g.rows = r1 - r0 + 1;
      g.cols = c1 - c0 + 1;
    }
    if (static_cast<int64_t>(g.rows) * g.cols > max_posts_local_layer) {
      throw ConfigError("", 0, "scene.local_layers",
                        "local layer of " + std::to_string(g.rows) + " x " +
                            std::to_string(g.cols) + " posts exceeds the limit of " +
                            std::to_string(max_posts_local_layer));
    }
    layers.push_back({"local", g, 0});
  }
  // Coarse to fine (a finer layer cuts its hole in the coarser ones).
  std::stable_sort(layers.begin(), layers.end(), [](const SceneLayer& x, const SceneLayer& y) {
    return GridSpacing_m(x.grid) > GridSpacing_m(y.grid);
  });
  for (size_t i = 0; i < layers.size(); ++i) layers[i].layer_id = static_cast<int>(i);
  return layers;
}

std::string EmbreeSceneStats::BriefReport() const {
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "embree scene: %d layers, %d tiles, %lld posts (%lld hole cells); sampled in "
                "%.3f s, built in %.3f s; embree %.1f MB, host %.1f MB",
                layers, tiles, static_cast<long long>(posts), static_cast<long long>(hole_cells),
                sample_time_s, build_time_s, embree_bytes / 1e6, host_bytes / 1e6);
  std::string out = buf;
  if (cropped_posts > 0) {
    out +=
        fmt::format("; {} posts outside the view and its shadow casters left out", cropped_posts);
  }
  return out;
}

struct EmbreeScene::Impl {
  EmbreeSceneConfig config;
  std::vector<SceneLayer> specs;
  std::vector<Layer> layers;
  std::vector<Tile> tiles;                      // index = geomID
  std::unique_ptr<TileNormals[]> tile_normals;  // one per tile
  const Eigen::Vector3f* EnsureTileNormals(unsigned geom) const;
  Eigen::Vector3d p_MG_M = Eigen::Vector3d::Zero();
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  EmbreeSceneStats stats;
  std::atomic<int64_t> mem[2] = {0, 0};
  double e2 = Ellipsoid::Moon().e2();

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  void Build(std::vector<std::vector<double>> heights);
  bool Refine(const Ray& ray, const Eigen::Vector3d& d, unsigned geom, float u, float v, float tfar,
              const Eigen::Vector3f& ng, RayHit* hit) const;
  bool SolveBilinear(const Layer& L, int r, int c, const Eigen::Vector3d& o,
                     const Eigen::Vector3d& d, double* s, double* a, double* b,
                     Eigen::Vector3d* n) const;
  bool SolveTriangles(const Layer& L, int r, int c, double fu, double fv, const Eigen::Vector3d& o,
                      const Eigen::Vector3d& d, double* s, Eigen::Vector3d* n, int* dr,
                      int* dc) const;
  void CastRange(std::span<const Ray> rays, std::span<RayHit> hits,
                 NormalDetail detail = NormalDetail::kGeometric) const;
  Eigen::Vector3d CalcShadingNormal(unsigned geom, float u, float v) const;
  void OccludedRange(std::span<const Ray> rays, std::span<uint8_t> occluded) const;
};

void EmbreeScene::Impl::Build(std::vector<std::vector<double>> heights) {
  const auto t0 = std::chrono::steady_clock::now();
  const Ellipsoid& ell = Ellipsoid::Moon();
  const double r_moon = ell.a();
  layers.resize(specs.size());
  int64_t host = 0;
  for (size_t k = 0; k < specs.size(); ++k) {
    Layer& L = layers[k];
    L.spec = specs[k];
    const GeoGrid& g = L.spec.grid;
    L.rows = g.rows;
    L.cols = g.cols;
    L.h = std::move(heights[k]);
    TRNSIM_DEMAND(L.h.size() == static_cast<size_t>(L.rows) * L.cols);
    L.cos_lat.resize(L.rows);
    L.sin_lat.resize(L.rows);
    L.n_lat.resize(L.rows);
    for (int r = 0; r < L.rows; ++r) {
      const double lat = g.lat_of_row(r);
      L.cos_lat[r] = std::cos(lat);
      L.sin_lat[r] = std::sin(lat);
      L.n_lat[r] = ell.a() / std::sqrt(1.0 - e2 * L.sin_lat[r] * L.sin_lat[r]);
    }
    L.cos_lon.resize(L.cols);
    L.sin_lon.resize(L.cols);
    for (int c = 0; c < L.cols; ++c) {
      L.cos_lon[c] = std::cos(g.lon_of_col(c));
      L.sin_lon[c] = std::sin(g.lon_of_col(c));
    }
    L.box = BoxOfGrid(g);
    L.wraps = std::abs(L.box.lon_span - kTwoPi) < 1e-9;
    const double spacing =
        std::max(std::abs(g.dlat_rad), g.dlon_rad * std::cos(0.5 * (L.box.lat_lo + L.box.lat_hi))) *
        r_moon;
    L.geodetic_patch = spacing > config.geodetic_patch_min_spacing_m;
    L.hole.assign(static_cast<size_t>(L.rows - 1) * (L.cols - 1), 0);
    int64_t finite = 0;
    for (double x : L.h) finite += std::isfinite(x) ? 1 : 0;
    if (finite == 0) {
      throw DataError(L.spec.name, "terrain layer has no finite height (no coverage)");
    }
    for (int r = 0; r + 1 < L.rows; ++r) {
      for (int c = 0; c + 1 < L.cols; ++c) {
        const bool bad = !std::isfinite(L.h[L.idx(r, c)]) || !std::isfinite(L.h[L.idx(r, c + 1)]) ||
                         !std::isfinite(L.h[L.idx(r + 1, c)]) ||
                         !std::isfinite(L.h[L.idx(r + 1, c + 1)]);
        if (bad) {
          L.hole[static_cast<size_t>(r) * (L.cols - 1) + c] = 1;
          ++stats.hole_cells;
        }
      }
    }
    stats.posts += static_cast<int64_t>(L.rows) * L.cols;
    host += static_cast<int64_t>(L.h.size() * sizeof(double) + L.hole.size() +
                                 (L.rows * 3 + L.cols * 2) * sizeof(double));
  }

  // Scene origin: the ground below the camera for a scene cut to one view
  // (float vertices are finest about the origin, and a cut global layer's
  // centre can lie on the far side of the Moon), else the centre of the
  // finest layer, on its surface.
  if (config.view_crop) {
    const Geodetic g = ell.CalcGeodetic(config.view_crop->p_MC_M);
    p_MG_M = ell.CalcCartesian({g.lat_rad, g.lon_rad, 0.0});
  } else {
    const Layer& F = layers.back();
    const int r = F.rows / 2, c = F.cols / 2;
    double h = F.h[F.idx(r, c)];
    if (!std::isfinite(h)) h = 0.0;
    p_MG_M = ell.CalcCartesian({F.spec.grid.lat_of_row(r), F.spec.grid.lon_of_col(c), h});
  }

  const std::string device_config = fmt::format("threads={}", CalcAvailableThreads());
  device = rtcNewDevice(device_config.c_str());
  if (!device) throw std::runtime_error("rtcNewDevice failed");
  rtcSetDeviceErrorFunction(device, ErrorCallback, nullptr);
  rtcSetDeviceMemoryMonitorFunction(device, MemoryMonitor, mem);
  scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, config.robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);

  // Tiles: each layer minus the cells wholly inside a finer layer.
  for (size_t k = 0; k < layers.size(); ++k) {
    const Layer& L = layers[k];
    const GeoGrid& g = L.spec.grid;
    std::vector<CellRect> rects = {{0, L.rows - 1, 0, L.cols - 1}};
    std::vector<LayerBox> finer_boxes;
    for (size_t j = k + 1; j < layers.size(); ++j) {
      const LayerBox& fb = layers[j].box;
      if (!L.box.Intersects(fb)) continue;
      finer_boxes.push_back(fb);
      double ra = (fb.lat_hi - g.lat0_rad) / g.dlat_rad, rb = (fb.lat_lo - g.lat0_rad) / g.dlat_rad;
      if (ra > rb) std::swap(ra, rb);
      double ca = WrapTwoPi(fb.lon_lo - g.lon0_rad);
      if (ca > kTwoPi - 1e-12) ca = 0.0;
      ca /= g.dlon_rad;
      const double cb = ca + fb.lon_span / g.dlon_rad;
      const CellRect hole_rect = {
          static_cast<int>(std::ceil(ra - 1e-9)), static_cast<int>(std::floor(rb + 1e-9)),
          static_cast<int>(std::ceil(ca - 1e-9)), static_cast<int>(std::floor(cb + 1e-9))};
      if (!hole_rect.empty()) rects = Subtract(rects, hole_rect);
    }
    const int tc = config.tile_cells;
    for (const CellRect& rect : rects) {
      for (int r0 = rect.r0; r0 < rect.r1; r0 += tc) {
        for (int c0 = rect.c0; c0 < rect.c1; c0 += tc) {
          Tile t;
          t.layer = static_cast<int>(k);
          t.layer_ptr = &L;
          t.r0 = r0;
          t.c0 = c0;
          t.nr = std::min(tc, rect.r1 - r0) + 1;
          t.nc = std::min(tc, rect.c1 - c0) + 1;
          const LayerBox tb = {std::min(g.lat_of_row(r0), g.lat_of_row(r0 + t.nr - 1)),
                               std::max(g.lat_of_row(r0), g.lat_of_row(r0 + t.nr - 1)),
                               g.lon_of_col(c0), (t.nc - 1) * g.dlon_rad};
          for (const LayerBox& fb : finer_boxes) {
            if (tb.Intersects(fb)) t.finer.push_back(fb);
          }
          for (int r = r0; r < r0 + t.nr - 1 && !t.has_holes; ++r) {
            for (int c = c0; c < c0 + t.nc - 1; ++c) {
              if (L.IsHole(r, c)) {
                t.has_holes = true;
                break;
              }
            }
          }
          tiles.push_back(std::move(t));
        }
      }
    }
  }
  // Vertices: the mean finite height stands in for no-data posts (their cells
  // are holes, rejected by the filter).
  std::vector<double> fill(layers.size(), 0.0);
  for (size_t k = 0; k < layers.size(); ++k) {
    double sum = 0.0;
    int64_t n = 0;
    for (double x : layers[k].h) {
      if (std::isfinite(x)) {
        sum += x;
        ++n;
      }
    }
    fill[k] = sum / static_cast<double>(n);
  }
  // Geometries and their buffers in tile order (geomID = tile index), the
  // vertices filled over the cores (each tile's from its own posts), then each
  // geometry committed and attached in order.
  tile_normals = std::make_unique<TileNormals[]>(tiles.size());
  std::vector<RTCGeometry> geoms(tiles.size());
  std::vector<float*> vertices(tiles.size());
  for (size_t i = 0; i < tiles.size(); ++i) {
    const Tile& t = tiles[i];
    geoms[i] = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_GRID);
    vertices[i] = static_cast<float*>(rtcSetNewGeometryBuffer(geoms[i], RTC_BUFFER_TYPE_VERTEX, 0,
                                                              RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                              static_cast<size_t>(t.nr) * t.nc));
  }
  ParallelFor(static_cast<int>(tiles.size()), CalcAvailableThreads(), [&](int i) {
    const Tile& t = tiles[i];
    const Layer& L = layers[t.layer];
    for (int r = 0; r < t.nr; ++r) {
      for (int c = 0; c < t.nc; ++c) {
        const int R = t.r0 + r, C = t.c0 + c;
        const double hh = L.h[L.idx(R, C)];
        const double hv = std::isfinite(hh) ? hh : fill[t.layer];
        const double nh = L.n_lat[R] + hv;
        const Eigen::Vector3d p(nh * L.cos_lat[R] * L.cos_lon[C], nh * L.cos_lat[R] * L.sin_lon[C],
                                (L.n_lat[R] * (1.0 - e2) + hv) * L.sin_lat[R]);
        const Eigen::Vector3d q = p - p_MG_M;  // double, then float
        float* out = vertices[i] + 3 * (static_cast<size_t>(r) * t.nc + c);
        out[0] = static_cast<float>(q.x());
        out[1] = static_cast<float>(q.y());
        out[2] = static_cast<float>(q.z());
      }
    }
  });
  for (size_t i = 0; i < tiles.size(); ++i) {
    Tile& t = tiles[i];
    RTCGeometry geom = geoms[i];
    auto* grid = static_cast<RTCGrid*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_GRID, 0, RTC_FORMAT_GRID, sizeof(RTCGrid), 1));
    grid->startVertexID = 0;
    grid->stride = static_cast<unsigned>(t.nc);
    grid->width = static_cast<unsigned short>(t.nc);
    grid->height = static_cast<unsigned short>(t.nr);
    if (t.has_holes || !t.finer.empty()) {
      rtcSetGeometryUserData(geom, &t);
      rtcSetGeometryIntersectFilterFunction(geom, TileFilter);
      rtcSetGeometryOccludedFilterFunction(geom, TileFilter);
    }
    rtcCommitGeometry(geom);
    const unsigned id = rtcAttachGeometry(scene, geom);
    TRNSIM_DEMAND(id == i);
    rtcReleaseGeometry(geom);
  }
  const auto t1 = std::chrono::steady_clock::now();
  rtcCommitScene(scene);
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE) {
    throw std::runtime_error("embree scene build failed (error " + std::to_string(err) + ")");
  }
  const auto t2 = std::chrono::steady_clock::now();
  stats.layers = static_cast<int>(layers.size());
  stats.tiles = static_cast<int>(tiles.size());
  stats.build_time_s = std::chrono::duration<double>(t2 - t0).count();
  stats.embree_bytes = mem[1].load();
  stats.host_bytes = host;
  spdlog::log(config.quiet ? spdlog::level::debug : spdlog::level::info, "{} (BVH commit {:.3f} s)",
              stats.BriefReport(), std::chrono::duration<double>(t2 - t1).count());
}

bool EmbreeScene::Impl::SolveBilinear(const Layer& L, int r, int c, const Eigen::Vector3d& o,
                                      const Eigen::Vector3d& d, double* s, double* a, double* b,
                                      Eigen::Vector3d* n) const {
  const double h00 = L.h[L.idx(r, c)], h10 = L.h[L.idx(r, c + 1)];
  const double h01 = L.h[L.idx(r + 1, c)], h11 = L.h[L.idx(r + 1, c + 1)];
  Eigen::Vector3d P, Pa, Pb;
  Eigen::Vector3d P00 = Eigen::Vector3d::Zero(), E1 = P00, E2 = P00, Q = P00;
  if (!L.geodetic_patch) {
    P00 = L.Vertex(r, c, e2);
    const Eigen::Vector3d P10 = L.Vertex(r, c + 1, e2);
    const Eigen::Vector3d P01 = L.Vertex(r + 1, c, e2);
    const Eigen::Vector3d P11 = L.Vertex(r + 1, c + 1, e2);
    E1 = P10 - P00;
    E2 = P01 - P00;
    Q = P11 - P10 - P01 + P00;
  }
  const GeoGrid& g = L.spec.grid;
  const double a_ell = Ellipsoid::Moon().a();
  for (int it = 0; it < 10; ++it) {
    if (L.geodetic_patch) {
      const double lat = g.lat_of_row(r + *b), lon = g.lon_of_col(c + *a);
      const double sl = std::sin(lat), cl = std::cos(lat), so = std::sin(lon), co = std::cos(lon);
      const double h = h00 * (1 - *a) * (1 - *b) + h10 * (*a) * (1 - *b) + h01 * (1 - *a) * (*b) +
                       h11 * (*a) * (*b);
      const double dh_da = (h10 - h00) * (1 - *b) + (h11 - h01) * (*b);
      const double dh_db = (h01 - h00) * (1 - *a) + (h11 - h10) * (*a);
      const double N = a_ell / std::sqrt(1.0 - e2 * sl * sl);
      const Eigen::Vector3d up(cl * co, cl * so, sl);
      P = Eigen::Vector3d((N + h) * cl * co, (N + h) * cl * so, (N * (1 - e2) + h) * sl);
      // d/dlon and d/dlat (dN/dlat neglected: a quasi-Newton Jacobian; the
      // residual is exact, so the root is).
      const Eigen::Vector3d d_lon((N + h) * cl * -so, (N + h) * cl * co, 0.0);
      const Eigen::Vector3d d_lat(-(N + h) * sl * co, -(N + h) * sl * so, (N * (1 - e2) + h) * cl);
      Pa = d_lon * g.dlon_rad + up * dh_da;
      Pb = d_lat * g.dlat_rad + up * dh_db;
    } else {
      P = P00 + *a * E1 + *b * E2 + (*a * *b) * Q;
      Pa = E1 + *b * Q;
      Pb = E2 + *a * Q;
    }
    const Eigen::Vector3d F = P - o - *s * d;
    if (it > 0 && F.squaredNorm() < 1e-18) {  // |F| < 1 nm: converged
      *n = Pa.cross(Pb);
      return true;
    }
    Eigen::Vector3d x;
    if (!Solve3(Pa, Pb, -d, -F, &x)) return false;
    *a += x[0];
    *b += x[1];
    *s += x[2];
    if (!std::isfinite(*s) || std::abs(*a) > 4 || std::abs(*b) > 4) return false;
    // Newton converges quadratically from Embree's hit: the error left after a
    // step of size |x| is ~ kappa |x|^2 (kappa ~ the patch's twist per cell,
    // < 1), and the quasi-Newton geodetic patch contracts by ~e^2 per step, so
    // a step below 1e-4 (m, and cells) leaves < 1e-7 m: accept without another
    // evaluation.
    if (std::abs(x[2]) < 1e-4 && std::abs(x[0]) < 1e-4 && std::abs(x[1]) < 1e-4) {
      *n = Pa.cross(Pb);
      return true;
    }
  }
  return false;
}

bool EmbreeScene::Impl::SolveTriangles(const Layer& L, int r, int c, double fu, double fv,
                                       const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                       double* s, Eigen::Vector3d* n, int* dr, int* dc) const {
  // Embree's split of a grid quad (v0 v1 v2 v3) = ((c,r) (c+1,r) (c+1,r+1)
  // (c,r+1)): triangles (v0 v1 v3) and (v2 v3 v1).
  const Eigen::Vector3d v0 = L.Vertex(r, c, e2), v1 = L.Vertex(r, c + 1, e2);
  const Eigen::Vector3d v2 = L.Vertex(r + 1, c + 1, e2), v3 = L.Vertex(r + 1, c, e2);
  const bool first = fu + fv <= 1.0;
  const Eigen::Vector3d& p0 = first ? v0 : v2;
  const Eigen::Vector3d& p1 = first ? v1 : v3;
  const Eigen::Vector3d& p2 = first ? v3 : v1;
  // Moller-Trumbore in double.
  const Eigen::Vector3d e1 = p1 - p0, e2v = p2 - p0;
  const Eigen::Vector3d pv = d.cross(e2v);
  const double det = e1.dot(pv);
  if (!(std::abs(det) > 1e-300)) return false;
  const Eigen::Vector3d tv = o - p0;
  const double bu = tv.dot(pv) / det;
  const Eigen::Vector3d qv = tv.cross(e1);
  const double bv = d.dot(qv) / det;
  *s = e2v.dot(qv) / det;
  *n = e1.cross(e2v);
  constexpr double kTol = 1e-9;
  *dr = 0;
  *dc = 0;
  if (bu >= -kTol && bv >= -kTol && bu + bv <= 1 + kTol) return true;
  // Outside this triangle: tell the caller which way to look.
  const double cu = first ? bu : 1 - bu;  // cell u of the hit on the triangle's plane
  const double cv = first ? bv : 1 - bv;
  if (cu < 0) *dc = -1;
  if (cu > 1) *dc = 1;
  if (cv < 0) *dr = -1;
  if (cv > 1) *dr = 1;
  return false;
}

bool EmbreeScene::Impl::Refine(const Ray& ray, const Eigen::Vector3d& d, unsigned geom, float u,
                               float v, float tfar, const Eigen::Vector3f& ng, RayHit* hit) const {
  // The refinement works in M, in double (vertices come from the layer tables).
  const Eigen::Vector3d& o = ray.origin_M;
  const Tile& t = tiles[geom];
  const Layer& L = layers[t.layer];
  const double cc = t.c0 + static_cast<double>(u) * (t.nc - 1);
  const double rr = t.r0 + static_cast<double>(v) * (t.nr - 1);
  int c = std::clamp(static_cast<int>(cc), t.c0, t.c0 + t.nc - 2);
  int r = std::clamp(static_cast<int>(rr), t.r0, t.r0 + t.nr - 2);
  double fu = cc - c, fv = rr - r;
  double s = tfar;
  Eigen::Vector3d n;
  bool ok = false;
  // Skip the refinement when Embree's float answer is already good enough:
  // its range error is a few float ulps of the coordinates (|o_G| + range),
  // magnified at grazing incidence; the bilinear surface also differs from
  // Embree's triangles by at most a quarter of the cell's twist.
  if (config.refine_tolerance_m > 0.0 && !L.geodetic_patch) {
    const Eigen::Vector3d ng_d = ng.cast<double>();
    const double cos_inc = std::abs(ng_d.dot(d)) / ng_d.norm();
    double bound = 4.0 * 5.97e-8 * ((o - p_MG_M).norm() + tfar) / std::max(cos_inc, 0.05);
    if (config.surface == SurfaceModel::kBilinear) {
      bound += 0.25 * std::abs(L.h[L.idx(r, c)] - L.h[L.idx(r, c + 1)] - L.h[L.idx(r + 1, c)] +
                               L.h[L.idx(r + 1, c + 1)]);
    }
    if (bound < config.refine_tolerance_m) {
      n = ng_d;
      ok = true;
    }
  }
  // Coarse cells always refine on the geodetic patch: their triangles are
  // chords that sag below the curved surface (7 cm for 1 km cells).
  const bool bilinear = config.surface == SurfaceModel::kBilinear || L.geodetic_patch;
  for (int hop = 0; hop < 4 && !ok; ++hop) {
    if ((hop > 0 || t.has_holes) && L.IsHole(r, c)) break;
    if (bilinear) {
      double a = fu, b = fv, ss = tfar;
      if (SolveBilinear(L, r, c, o, d, &ss, &a, &b, &n)) {
        constexpr double kTol = 1e-9;
        if (a >= -kTol && a <= 1 + kTol && b >= -kTol && b <= 1 + kTol) {
          s = ss;
          ok = true;
          break;
        }
        const int dc = a < 0 ? -static_cast<int>(std::ceil(-a)) : (a > 1 ? static_cast<int>(a) : 0);
        const int dr = b < 0 ? -static_cast<int>(std::ceil(-b)) : (b > 1 ? static_cast<int>(b) : 0);
        c += dc;
        r += dr;
        fu = std::clamp(a - dc, 0.0, 1.0);
        fv = std::clamp(b - dr, 0.0, 1.0);
      } else {
        break;
      }
    } else {
      int dr = 0, dc = 0;
      double ss = 0;
      if (SolveTriangles(L, r, c, fu, fv, o, d, &ss, &n, &dr, &dc)) {
        s = ss;
        ok = true;
        break;
      }
      if (dr == 0 && dc == 0) {
        // The other triangle of the same cell.
        fu = 1.0 - fu;
        fv = 1.0 - fv;
        if (hop > 0) break;
        continue;
      }
      r += dr;
      c += dc;
      fu = dc > 0 ? 0.1 : (dc < 0 ? 0.9 : fu);
      fv = dr > 0 ? 0.1 : (dr < 0 ? 0.9 : fv);
    }
    if (L.wraps) {
      if (c < 0) c += L.cols - 1;
      if (c >= L.cols - 1) c -= L.cols - 1;
    }
    if (r < 0 || r >= L.rows - 1 || c < 0 || c >= L.cols - 1) break;
  }
  if (!ok || !(s >= 0.0) || s > ray.max_range_m) {
    // Fall back to Embree's float answer (the ray hit the mesh but the
    // refinement left the modelled cells, e.g. a grazing ray at an edge).
    s = tfar;
    n = ng.cast<double>();
  }
  hit->hit = true;
  hit->range_m = s;
  hit->p_MQ_M = ray.origin_M + s * d;
  n.normalize();
  if (n.dot(hit->p_MQ_M) < 0) n = -n;
  hit->normal_M = n;
  hit->layer = L.spec.layer_id;
  hit->albedo = kNaN;
  return ok;
}

namespace {

// Loads ray k of a 16-wide packet (in G); false for a degenerate ray, which
// stays inactive. `dir` receives the unit direction in M.
bool LoadPacketRay(const Ray& ray, const Eigen::Vector3d& p_MG_M, size_t k, RTCRay16* r,
                   Eigen::Vector3d* dir) {
  const double dn = ray.dir_M.norm();
  if (!(dn > 0) || !std::isfinite(dn) || !ray.origin_M.allFinite() || !(ray.max_range_m >= 0)) {
    return false;
  }
  *dir = ray.dir_M / dn;
  const Eigen::Vector3d og = ray.origin_M - p_MG_M;
  r->org_x[k] = static_cast<float>(og.x());
  r->org_y[k] = static_cast<float>(og.y());
  r->org_z[k] = static_cast<float>(og.z());
  r->dir_x[k] = static_cast<float>(dir->x());
  r->dir_y[k] = static_cast<float>(dir->y());
  r->dir_z[k] = static_cast<float>(dir->z());
  r->tnear[k] = 0.0f;
  // A little slack so the refinement can decide hits right at max range.
  r->tfar[k] = std::isfinite(ray.max_range_m)
                   ? static_cast<float>(ray.max_range_m * (1 + 1e-6) + 1e-3)
                   : std::numeric_limits<float>::infinity();
  r->time[k] = 0.0f;
  r->mask[k] = 0xFFFFFFFFu;
  r->id[k] = static_cast<unsigned>(k);
  r->flags[k] = 0;
  return true;
}

}  // namespace

const Eigen::Vector3f* EmbreeScene::Impl::EnsureTileNormals(unsigned geom) const {
  TileNormals& tn = tile_normals[geom];
  if (tn.ready.load(std::memory_order_acquire)) return tn.normals.data();
  const std::lock_guard<std::mutex> lock(tn.mutex);
  if (tn.ready.load(std::memory_order_relaxed)) return tn.normals.data();
  const Tile& t = tiles[geom];
  const Layer& L = *t.layer_ptr;
  tn.normals.resize(static_cast<size_t>(t.nr) * t.nc);
  // Central differences (one-sided at the layer's edges), turned outward.
  for (int r = t.r0; r < t.r0 + t.nr; ++r) {
    const int ra = std::max(r - 1, 0), rb = std::min(r + 1, L.rows - 1);
    for (int c = t.c0; c < t.c0 + t.nc; ++c) {
      const int ca = std::max(c - 1, 0), cb = std::min(c + 1, L.cols - 1);
      const Eigen::Vector3d ex = L.Vertex(r, cb, e2) - L.Vertex(r, ca, e2);
      const Eigen::Vector3d ey = L.Vertex(rb, c, e2) - L.Vertex(ra, c, e2);
      Eigen::Vector3d n = ex.cross(ey).normalized();
      if (n.dot(L.Vertex(r, c, e2)) < 0) n = -n;
      tn.normals[static_cast<size_t>(r - t.r0) * t.nc + (c - t.c0)] = n.cast<float>();
    }
  }
  tn.ready.store(true, std::memory_order_release);
  return tn.normals.data();
}

Eigen::Vector3d EmbreeScene::Impl::CalcShadingNormal(unsigned geom, float u, float v) const {
  // Single precision: the normals are stored as floats, and u, v are Embree's.
  const Tile& t = tiles[geom];
  const Eigen::Vector3f* normals = EnsureTileNormals(geom);
  const float cc = u * static_cast<float>(t.nc - 1);
  const float rr = v * static_cast<float>(t.nr - 1);
  const int c = std::clamp(static_cast<int>(cc), 0, t.nc - 2);
  const int r = std::clamp(static_cast<int>(rr), 0, t.nr - 2);
  const float fu = std::clamp(cc - static_cast<float>(c), 0.0f, 1.0f);
  const float fv = std::clamp(rr - static_cast<float>(r), 0.0f, 1.0f);
  const Eigen::Vector3f* n0 = normals + static_cast<size_t>(r) * t.nc + c;
  const Eigen::Vector3f* n1 = n0 + t.nc;
  const Eigen::Vector3f n =
      (1 - fv) * ((1 - fu) * n0[0] + fu * n0[1]) + fv * ((1 - fu) * n1[0] + fu * n1[1]);
  return (n * (1.0f / std::sqrt(n.squaredNorm()))).cast<double>();  // NaN next to a hole
}

void EmbreeScene::Impl::CastRange(std::span<const Ray> rays, std::span<RayHit> hits,
                                  NormalDetail detail) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  Eigen::Vector3d dirs[16];
  const size_t end = rays.size();
  for (size_t i0 = 0; i0 < end; i0 += 16) {
    const size_t n = std::min<size_t>(16, end - i0);
    for (size_t k = 0; k < 16; ++k) {
      valid[k] = 0;
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      if (k >= n || !LoadPacketRay(rays[i0 + k], p_MG_M, k, &rh.ray, &dirs[k])) continue;
      valid[k] = -1;
      rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, scene, &ctx, &rh);
    for (size_t k = 0; k < n; ++k) {
      RayHit& out = hits[i0 + k];
      if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
        out = RayHit{};
        continue;
      }
      const Ray& ray = rays[i0 + k];
      Refine(ray, dirs[k], rh.hit.geomID[k], rh.hit.u[k], rh.hit.v[k], rh.ray.tfar[k],
             Eigen::Vector3f(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]), &out);
      if (out.range_m > ray.max_range_m) {
        out = RayHit{};
      } else {
        out.shading_normal_M = detail == NormalDetail::kShading
                                   ? CalcShadingNormal(rh.hit.geomID[k], rh.hit.u[k], rh.hit.v[k])
                                   : Eigen::Vector3d::Constant(kNaN);
      }
    }
  }
}

void EmbreeScene::Impl::OccludedRange(std::span<const Ray> rays,
                                      std::span<uint8_t> occluded) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRay16 r;
  alignas(64) int valid[16];
  Eigen::Vector3d dir;
  const size_t end = rays.size();
  for (size_t i0 = 0; i0 < end; i0 += 16) {
    const size_t n = std::min<size_t>(16, end - i0);
    for (size_t k = 0; k < 16; ++k) {
      valid[k] = 0;
      if (k >= n) continue;
      occluded[i0 + k] = 0;
      if (LoadPacketRay(rays[i0 + k], p_MG_M, k, &r, &dir)) valid[k] = -1;
    }
    rtcOccluded16(valid, scene, &ctx, &r);
    // Embree sets tfar to -inf for an occluded ray.
    for (size_t k = 0; k < n; ++k) {
      if (valid[k] != 0 && r.tfar[k] < 0.0f) occluded[i0 + k] = 1;
    }
  }
}

namespace {

// Rows [r0, r1] and columns [c0, c1] of a layer's posts.
struct PostRect {
  int r0 = std::numeric_limits<int>::max(), r1 = -1, c0 = std::numeric_limits<int>::max(), c1 = -1;
};

// The part of each layer a view needs (EmbreeSceneConfig::view_crop): for a
// layer with a seen block, the rectangle of its seen blocks grown toward the
// sun by the farthest shadow caster; for one without, the whole layer (it may
// cast shadows). Empty when nothing is to be cut: no block seen, or the sun
// so low that a caster may lie anywhere. `height_at(k, r, c)` is the height
// of post (r, c) of layer k (NaN: none).
template <class HeightAt>
std::vector<PostRect> FindViewRects(const SceneViewCrop& v, const std::vector<SceneLayer>& layers,
                                    const HeightAt& height_at) {
  constexpr int kBlock = 32;
  const Ellipsoid& ell = Ellipsoid::Moon();
  // The field's four side planes and the plane through the camera, normals
  // pointing out of the field, in C.
  const std::array<Eigen::Vector3d, 5> out_normals = {
      Eigen::Vector3d(1.0, 0.0, -v.tan_x_max).normalized(),
      Eigen::Vector3d(-1.0, 0.0, v.tan_x_min).normalized(),
      Eigen::Vector3d(0.0, 1.0, -v.tan_y_max).normalized(),
      Eigen::Vector3d(0.0, -1.0, v.tan_y_min).normalized(), Eigen::Vector3d(0.0, 0.0, -1.0)};
  const bool sun = v.to_sun_M.squaredNorm() > 0.0;
  const Eigen::Vector3d to_sun = sun ? v.to_sun_M.normalized() : Eigen::Vector3d::Zero();
  double min_sun_el = kPi / 2;
  // All layers' lowest and highest height (seen or not: a caster may be unseen).
  double h_lo = std::numeric_limits<double>::infinity(), h_hi = -h_lo;
  std::vector<PostRect> seen(layers.size());
  bool any = false;
  for (size_t k = 0; k < layers.size(); ++k) {
    const GeoGrid& g = layers[k].grid;
    for (int r0 = 0; r0 + 1 < g.rows; r0 += kBlock) {
      const int r1 = std::min(r0 + kBlock, g.rows - 1);
      for (int c0 = 0; c0 + 1 < g.cols; c0 += kBlock) {
        const int c1 = std::min(c0 + kBlock, g.cols - 1);
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (int r = r0; r <= r1; ++r) {
          for (int c = c0; c <= c1; ++c) {
            const double x = height_at(k, r, c);
            if (!std::isfinite(x)) continue;
            lo = std::min(lo, x);
            hi = std::max(hi, x);
          }
        }
        if (!(hi >= lo)) continue;
        h_lo = std::min(h_lo, lo);
        h_hi = std::max(h_hi, hi);
        std::array<Eigen::Vector3d, 8> q;
        int i = 0;
        for (int rr : {r0, r1}) {
          for (int cc : {c0, c1}) {
            for (double hh : {lo, hi}) {
              const Eigen::Vector3d p = ell.CalcCartesian({g.lat_of_row(rr), g.lon_of_col(cc), hh});
              q[i++] = v.R_MC.transpose() * (p - v.p_MC_M);
            }
          }
        }
        // The surface bulges between the corners by up to diagonal^2 / (8 R).
        const double diag = (q[0] - q[7]).norm();
        const double margin = diag * diag / (8.0 * ell.b()) + 1.0;
        bool outside = false;
        for (const Eigen::Vector3d& nrm : out_normals) {
          bool all = true;
          for (const Eigen::Vector3d& x : q) all = all && nrm.dot(x) > margin;
          outside = outside || all;
        }
        if (outside) continue;
        // The sun's lowest elevation over the seen blocks (at the block's
        // centre, less its angular size).
        if (sun) {
          const Eigen::Vector3d up =
              ell.CalcNormal(g.lat_of_row(0.5 * (r0 + r1)), g.lon_of_col(0.5 * (c0 + c1)));
          min_sun_el = std::min(min_sun_el,
                                std::asin(std::clamp(up.dot(to_sun), -1.0, 1.0)) - diag / ell.b());
        }
        PostRect& s = seen[k];
        s.r0 = std::min(s.r0, r0);
        s.r1 = std::max(s.r1, r1);
        s.c0 = std::min(s.c0, c0);
        s.c1 = std::max(s.c1, c1);
        any = true;
      }
    }
  }
  if (!any) return {};
  // The farthest horizontal distance d from a seen point to a shadow caster:
  // the shadow ray stands d tan(el) + d^2 / (2 R) above the surface there
  // (the surface falls away from the tangent plane), and a caster at most
  // h_hi - h_lo above the seen point. Toward the sun's azimuth at the
  // camera's nadir, with 10 % of d to either side for its change over the
  // scene.
  double reach_east_pos = 0.0, reach_east_neg = 0.0, reach_north_pos = 0.0, reach_north_neg = 0.0;
  if (sun) {
    if (!(min_sun_el > 1e-3)) return {};  // a sun on the horizon: casters anywhere
    const double t = std::tan(min_sun_el), R = ell.b();
    const double d = R * (std::sqrt(t * t + 2.0 * (h_hi - h_lo) / R) - t);
    const Geodetic gc = ell.CalcGeodetic(v.p_MC_M);
    const Eigen::Vector3d s = ell.CalcRotationEnu(gc.lat_rad, gc.lon_rad).transpose() * to_sun;
    const double hs = std::hypot(s.x(), s.y());
    const double e = hs > 0.0 ? s.x() / hs : 0.0, n = hs > 0.0 ? s.y() / hs : 0.0;
    reach_east_pos = std::max(0.0, e) * d + 0.1 * d;
    reach_east_neg = std::max(0.0, -e) * d + 0.1 * d;
    reach_north_pos = std::max(0.0, n) * d + 0.1 * d;
    reach_north_neg = std::max(0.0, -n) * d + 0.1 * d;
  }
  std::vector<PostRect> rects(layers.size());
  for (size_t k = 0; k < layers.size(); ++k) {
    const PostRect& s = seen[k];
    const GeoGrid& g = layers[k].grid;
    if (s.r1 < 0) {  // nothing of it seen: kept whole
      rects[k] = {0, g.rows - 1, 0, g.cols - 1};
      continue;
    }
    // Metres per row and (at the rows' poleward edge) per column, on the
    // smaller radius: never fewer posts than the reach needs.
    const double m_row = std::abs(g.dlat_rad) * ell.b();
    const double cos_lat = std::min(std::cos(g.lat_of_row(s.r0)), std::cos(g.lat_of_row(s.r1)));
    const double m_col = g.dlon_rad * std::max(cos_lat, 1e-6) * ell.b();
    // Rows run north for dlat > 0; one post more on every side.
    const double north_rows = reach_north_pos / m_row, south_rows = reach_north_neg / m_row;
    const int grow_up = static_cast<int>(std::ceil(g.dlat_rad > 0 ? north_rows : south_rows)) + 1;
    const int grow_down = static_cast<int>(std::ceil(g.dlat_rad > 0 ? south_rows : north_rows)) + 1;
    const int grow_east = static_cast<int>(std::ceil(reach_east_pos / m_col)) + 1;
    const int grow_west = static_cast<int>(std::ceil(reach_east_neg / m_col)) + 1;
    rects[k] = {std::max(0, s.r0 - grow_down), std::min(g.rows - 1, s.r1 + grow_up),
                std::max(0, s.c0 - grow_west), std::min(g.cols - 1, s.c1 + grow_east)};
  }
  return rects;
}

// Layer `g` cut to `rect` (the same posts).
GeoGrid CutGrid(const GeoGrid& g, const PostRect& rect) {
  GeoGrid cut = g;
  cut.lat0_rad = g.lat_of_row(rect.r0);
  cut.lon0_rad = g.lon_of_col(rect.c0);
  cut.rows = rect.r1 - rect.r0 + 1;
  cut.cols = rect.c1 - rect.c0 + 1;
  return cut;
}

}  // namespace

EmbreeScene::EmbreeScene(const TerrainSource& terrain, std::vector<SceneLayer> layers,
                         const EmbreeSceneConfig& config)
    : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  if (layers.empty()) throw ConfigError("", 0, "scene", "no terrain layers to build");
  int64_t posts = 0;
  for (const SceneLayer& l : layers) {
    if (l.grid.rows < 2 || l.grid.cols < 2 || l.grid.dlat_rad == 0 || !(l.grid.dlon_rad > 0)) {
      throw ConfigError("", 0, "scene.layers", "layer '" + l.name + "' has a bad grid");
    }
    posts += static_cast<int64_t>(l.grid.rows) * l.grid.cols;
  }
  if (posts > config.max_posts) {
    throw ConfigError(
        "", 0, "scene.max_posts",
        std::to_string(posts) + " posts exceed max_posts " + std::to_string(config.max_posts));
  }
  const auto t0 = std::chrono::steady_clock::now();
  // One layer on the source's own raster posts: the view is found from the
  // raster's heights and only its posts are sampled.
  const GeoRaster* raster = terrain.ellipsoidal_raster();
  const bool raster_layer =
      raster != nullptr && layers.size() == 1 && layers[0].grid.rows == raster->rows() &&
      (layers[0].grid.cols == raster->cols() ||
       (raster->wraps_longitude() && layers[0].grid.cols == raster->cols() + 1)) &&
      layers[0].grid.lat0_rad == raster->grid().lat0_rad &&
      layers[0].grid.lon0_rad == raster->grid().lon0_rad &&
      layers[0].grid.dlat_rad == raster->grid().dlat_rad &&
      layers[0].grid.dlon_rad == raster->grid().dlon_rad;
  if (config.view_crop && raster_layer) {
    const std::vector<PostRect> rects =
        FindViewRects(*config.view_crop, layers, [&](size_t, int r, int c) {
          return static_cast<double>(raster->at(r, c % raster->cols()));
        });
    if (!rects.empty()) layers[0].grid = CutGrid(layers[0].grid, rects[0]);
  }
  std::vector<std::vector<double>> heights(layers.size());
  const unsigned nthreads = static_cast<unsigned>(std::min(4, CalcAvailableThreads()));
  for (size_t k = 0; k < layers.size(); ++k) {
    const GeoGrid& g = layers[k].grid;
    std::vector<double>& h = heights[k];
    h.resize(static_cast<size_t>(g.rows) * g.cols);
    // Detail the layer's posts can hold (env/world_detail.h).
    const double spacing_m = GridSpacing_m(g);
    terrain.PrefetchGrid(g, spacing_m, static_cast<int>(nthreads));
    ParallelFor(g.rows, static_cast<int>(nthreads), [&](int r) {
      const double lat = g.lat_of_row(r);
      for (int c = 0; c < g.cols; ++c) {
        h[static_cast<size_t>(r) * g.cols + c] =
            terrain.CalcHeightAt(lat, WrapLongitude(g.lon_of_col(c)), spacing_m);
      }
    });
  }
  if (config.view_crop && !raster_layer) {
    const std::vector<PostRect> rects =
        FindViewRects(*config.view_crop, layers, [&](size_t k, int r, int c) {
          return heights[k][static_cast<size_t>(r) * layers[k].grid.cols + c];
        });
    for (size_t k = 0; k < rects.size(); ++k) {
      const GeoGrid& g = layers[k].grid;
      const PostRect& q = rects[k];
      if (q.r0 == 0 && q.c0 == 0 && q.r1 == g.rows - 1 && q.c1 == g.cols - 1) continue;
      const GeoGrid cut = CutGrid(g, q);
      std::vector<double> h(static_cast<size_t>(cut.rows) * cut.cols);
      for (int r = 0; r < cut.rows; ++r) {
        std::copy_n(heights[k].begin() + static_cast<std::ptrdiff_t>(q.r0 + r) * g.cols + q.c0,
                    cut.cols, h.begin() + static_cast<std::ptrdiff_t>(r) * cut.cols);
      }
      layers[k].grid = cut;
      heights[k] = std::move(h);
    }
  }
  int64_t kept = 0;
  for (const SceneLayer& l : layers) kept += static_cast<int64_t>(l.grid.rows) * l.grid.cols;
  impl_->stats.cropped_posts = posts - kept;
  impl_->stats.sample_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  impl_->specs = std::move(layers);
  impl_->Build(std::move(heights));
}

EmbreeScene::EmbreeScene(std::vector<SceneLayer> layers, std::vector<std::vector<double>> heights,
                         const EmbreeSceneConfig& config)
    : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  if (layers.empty() || layers.size() != heights.size()) {
    throw ConfigError("", 0, "scene", "layers and heights do not match");
  }
  for (size_t k = 0; k < layers.size(); ++k) {
    if (heights[k].size() != static_cast<size_t>(layers[k].grid.rows) * layers[k].grid.cols) {
      throw ConfigError("", 0, "scene.layers",
                        "heights of '" + layers[k].name + "' have the wrong size");
    }
  }
  impl_->specs = std::move(layers);
  impl_->Build(std::move(heights));
}

EmbreeScene::~EmbreeScene() = default;

RayHit EmbreeScene::CastRay(const Ray& ray) const {
  RayHit out;
  const double dn = ray.dir_M.norm();
  if (!(dn > 0) || !std::isfinite(dn) || !ray.origin_M.allFinite() || !(ray.max_range_m >= 0)) {
    return out;
  }
  const Eigen::Vector3d d = ray.dir_M / dn;
  const Eigen::Vector3d og = ray.origin_M - impl_->p_MG_M;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(og.x());
  rh.ray.org_y = static_cast<float>(og.y());
  rh.ray.org_z = static_cast<float>(og.z());
  rh.ray.dir_x = static_cast<float>(d.x());
  rh.ray.dir_y = static_cast<float>(d.y());
  rh.ray.dir_z = static_cast<float>(d.z());
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::isfinite(ray.max_range_m)
                    ? static_cast<float>(ray.max_range_m * (1 + 1e-6) + 1e-3)
                    : std::numeric_limits<float>::infinity();
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  impl_->Refine(ray, d, rh.hit.geomID, rh.hit.u, rh.hit.v, rh.ray.tfar,
                Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z), &out);
  if (out.range_m > ray.max_range_m) return RayHit{};
  return out;
}

void EmbreeScene::CastRays(const std::vector<Ray>& rays, std::vector<RayHit>* hits) const {
  CastRays(rays, hits, impl_->config.num_threads);
}

void EmbreeScene::CastRays(const std::vector<Ray>& rays, std::vector<RayHit>* hits,
                           int num_threads) const {
  hits->resize(rays.size());
  constexpr size_t kChunk = 1024;  // rays per work item (a multiple of 16)
  const std::span<const Ray> all_rays(rays);
  const std::span<RayHit> all_hits(*hits);
  if (num_threads <= 1 || rays.size() <= kChunk) {
    impl_->CastRange(all_rays, all_hits);
    return;
  }
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t b = next.fetch_add(kChunk); b < rays.size(); b = next.fetch_add(kChunk)) {
      const size_t n = std::min(kChunk, rays.size() - b);
      impl_->CastRange(all_rays.subspan(b, n), all_hits.subspan(b, n));
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < num_threads; ++i) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

void EmbreeScene::CastRayBatch(std::span<const Ray> rays, std::span<RayHit> hits,
                               NormalDetail detail) const {
  TRNSIM_DEMAND(hits.size() == rays.size());
  impl_->CastRange(rays, hits, detail);
}

void EmbreeScene::CalcOccludedBatch(std::span<const Ray> rays, std::span<uint8_t> occluded) const {
  TRNSIM_DEMAND(occluded.size() == rays.size());
  impl_->OccludedRange(rays, occluded);
}

void EmbreeScene::set_num_threads(int num_threads) {
  impl_->config.num_threads = std::max(1, num_threads);
}

const EmbreeSceneStats& EmbreeScene::stats() const { return impl_->stats; }
const EmbreeSceneConfig& EmbreeScene::config() const { return impl_->config; }
const std::vector<SceneLayer>& EmbreeScene::layers() const { return impl_->specs; }
const Eigen::Vector3d& EmbreeScene::p_MG_M() const { return impl_->p_MG_M; }
void* EmbreeScene::native_scene() const { return impl_->scene; }

}  // namespace trnsim
