// trnsim terrain: generate procedural terrain, query a DEM.
//
//   trnsim terrain generate CONFIG.yaml --out DEM.tif
//   trnsim terrain generate WORLD.yaml --center LAT,LON --size-m E,N --spacing-m S --out DEM.tif
//   trnsim terrain features WORLD.yaml --center LAT,LON --size-m E,N [--d-min-m D] --out F.csv
//   trnsim terrain query DEM --lat D --lon D [--interp bilinear|bicubic]
//
// generate reads a procedural terrain config (data/terrain/procedural_site.yaml)
// and writes a float32 GeoTIFF in the Moon's geographic coordinates (heights
// above the simulation ellipsoid), atomically. Given a world (a terrain stack,
// .yaml with a top-level `terrain:`), it writes any region at any spacing from
// it instead: each post holds what posts that far apart can (env/world_detail.h).
// features writes the craters and rocks of the world's detail layers whose
// centres lie in the region (truth for scoring TRN and HDA). query prints one JSON line
//   {"height_m": ..., "slope_deg": ..., "reference": "ellipsoid"}
// with the height above the simulation's ellipsoid and the slope from the
// surface normal. DEM is any raster GDAL reads (PDS3 .LBL, GeoTIFF, ISIS3 .cub),
// a procedural config (.yaml, generated in memory) or a terrain stack config
// (.yaml with a top-level `terrain:` mapping).

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "core/config.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/output.h"
#include "core/threads.h"
#include "env/dem.h"
#include "env/procedural.h"
#include "env/terrain_stack.h"
#include "env/world_detail.h"
#include "hda/hda.h"
#include "sim/hda_products.h"

namespace trnsim::apps {
namespace {

struct GenerateArgs {
  std::string config;
  std::string out;
  std::string center;
  std::string size_m;
  double spacing_m = 0.0;
};

struct FeaturesArgs {
  std::string world;
  std::string center;
  std::string size_m;
  double d_min_m = 1.0;
  std::string out;
};

struct TruthArgs {
  std::string world;
  std::string center;
  std::string size_m;
  double spacing_m = 0.1;
  double footprint_m = 12.0;
  double max_slope_deg = 10.0;
  double max_roughness_m = 0.3;
  std::string out;
};

struct QueryArgs {
  std::string dem;
  double lat_deg = NAN;
  double lon_deg = NAN;
  std::string interp = "bilinear";
};

ProgressFn LogProgress() {
  auto next = std::make_shared<double>(0.1);
  return [next](double f, const std::string& stage) {
    if (f + 1e-12 >= *next) {
      spdlog::info("terrain generate: {:3.0f} % ({})", 100.0 * f, stage);
      while (*next <= f + 1e-12) *next += 0.1;
    }
  };
}

bool HasTerrainKey(const std::string& path) { return ConfigNode::LoadFile(path).Has("terrain"); }

struct Region {
  double lat_rad = 0, lon_rad = 0, size_east_m = 0, size_north_m = 0;
};

Region ParseRegion(const std::string& center, const std::string& size_m) {
  if (center.empty()) throw UsageError("--center LAT,LON is required with a world");
  if (size_m.empty()) throw UsageError("--size-m E,N is required with a world");
  const std::vector<double> ll = ParseNumbers(center, "--center", 2);
  const std::vector<double> sz = ParseNumbers(size_m, "--size-m", 2);
  if (!(std::abs(ll[0]) <= 90.0) || !std::isfinite(ll[1])) {
    throw UsageError("--center: latitude in [-90, 90] deg and a finite longitude");
  }
  if (!(sz[0] > 0) || !(sz[1] > 0) || sz[0] > 2e6 || sz[1] > 2e6) {
    throw UsageError("--size-m: both sizes in (0, 2000000] m");
  }
  return {ll[0] * kDegToRad, WrapLongitude(ll[1] * kDegToRad), sz[0], sz[1]};
}

void RunGenerateWorld(const GenerateArgs& a) {
  const Region reg = ParseRegion(a.center, a.size_m);
  if (!(a.spacing_m > 0)) throw UsageError("--spacing-m (> 0) is required with a world");
  const double cells = (reg.size_east_m / a.spacing_m) * (reg.size_north_m / a.spacing_m);
  if (cells > 1.0e8) {
    throw UsageError(fmt::format("--size-m / --spacing-m: {:.3g} posts; at most 1e8", cells));
  }
  const auto world = OpenWorld(a.config);
  const GeoGrid grid =
      MakeLocalGrid(reg.lat_rad, reg.lon_rad, reg.size_east_m, reg.size_north_m, a.spacing_m);
  spdlog::info("terrain generate: {} x {} posts at {:.4g} m around ({:.6f}, {:.6f}) deg of {}",
               grid.cols, grid.rows, a.spacing_m, reg.lat_rad * kRadToDeg, reg.lon_rad * kRadToDeg,
               world->description());
  GeoRaster ras(grid);
  std::vector<float>& d = ras.mutable_data();
  int64_t holes = 0;
  for (int r = 0; r < grid.rows; ++r) {
    const double lat = grid.lat_of_row(r);
    for (int c = 0; c < grid.cols; ++c) {
      const double h = world->CalcHeightAt(lat, WrapLongitude(grid.lon_of_col(c)), a.spacing_m);
      if (!std::isfinite(h)) ++holes;
      d[static_cast<size_t>(r) * grid.cols + c] = static_cast<float>(h);
    }
    if (grid.rows >= 10 && r % (grid.rows / 10) == 0 && r > 0) {
      spdlog::info("terrain generate: {:3.0f} %", 100.0 * r / grid.rows);
    }
  }
  if (holes > 0) {
    throw DataError(a.config, fmt::format("{} of the region's posts lie outside the world's "
                                          "coverage; choose a region inside it",
                                          holes));
  }
  ras.Update();
  DemWriteOptions opt;
  opt.metadata["TRNSIM_SOURCE"] = "trnsim terrain generate " + a.config;
  opt.metadata["TRNSIM_SPACING_M"] = fmt::format("{}", a.spacing_m);
  WriteDem(ras, a.out, opt);
  spdlog::info("terrain generate: wrote {} ({} x {} posts)", a.out, grid.cols, grid.rows);
}

// Slope and roughness truth of a world at a footprint: the heights at the
// grid's spacing (the detail its posts hold), then the hazard map's per-cell
// rule without margins and its site selection (hda/hda.h), written as the
// hazard products (sim/hda_products.h).
void RunTruth(const TruthArgs& a) {
  const Region reg = ParseRegion(a.center, a.size_m);
  if (!(a.spacing_m >= 0.02 && a.spacing_m <= 1.0)) {
    throw UsageError("--spacing-m must be in [0.02, 1] (the hazard grid's range)");
  }
  if (!(a.footprint_m >= 4.0 * a.spacing_m)) {
    throw UsageError("--footprint-m must be at least 4 posts (4 * --spacing-m)");
  }
  if (!(std::min(reg.size_east_m, reg.size_north_m) >= a.footprint_m)) {
    throw UsageError("--size-m must hold the footprint on both sides");
  }
  if (!(a.max_slope_deg > 0 && a.max_slope_deg < 90) || !(a.max_roughness_m > 0)) {
    throw UsageError("--max-slope-deg must be in (0, 90) and --max-roughness-m > 0");
  }
  const auto world = OpenWorld(a.world);
  const LandingFrame L(reg.lat_rad, reg.lon_rad);
  ElevationGrid g;
  g.resolution_m = a.spacing_m;
  g.cols = static_cast<int>(std::floor(reg.size_east_m / a.spacing_m)) + 1;
  g.rows = static_cast<int>(std::floor(reg.size_north_m / a.spacing_m)) + 1;
  constexpr int64_t kMaxCells = 25'000'000;
  if (static_cast<int64_t>(g.rows) * g.cols > kMaxCells) {
    throw UsageError(
        fmt::format("{} x {} cells exceed {}; ask a smaller --size-m or a larger "
                    "--spacing-m",
                    g.cols, g.rows, kMaxCells));
  }
  g.e0_m = -0.5 * (g.cols - 1) * a.spacing_m;
  g.n0_m = -0.5 * (g.rows - 1) * a.spacing_m;
  g.z_m.assign(static_cast<size_t>(g.rows) * g.cols, std::numeric_limits<float>::quiet_NaN());
  const Ellipsoid& e = Ellipsoid::Moon();
  ParallelFor(g.rows, CalcAvailableThreads(), [&](int i) {
    for (int j = 0; j < g.cols; ++j) {
      const Geodetic q = L.GeodeticOfL(Eigen::Vector3d(g.e_of(j), g.n_of(i), 0.0));
      const double h = world->CalcHeightAt(q.lat_rad, q.lon_rad, a.spacing_m);
      if (!std::isfinite(h)) continue;
      g.z_m[g.index(i, j)] =
          static_cast<float>(L.ToL(e.CalcCartesian({q.lat_rad, q.lon_rad, h})).z());
    }
  });
  HdaConfig cfg;
  cfg.vehicle.footprint_diameter_m = a.footprint_m;
  cfg.vehicle.max_slope_rad = a.max_slope_deg * kDegToRad;
  cfg.vehicle.max_roughness_m = a.max_roughness_m;
  cfg.grid_resolution_m = a.spacing_m;
  cfg.max_region_size_m = std::max(reg.size_east_m, reg.size_north_m);
  cfg.roughness_margin_m = 0.0;
  cfg.slope_margin_rad = 0.0;
  cfg.site_margin_m = 0.0;
  const HdaResult r = CalcHazardMapFromGrid(g, cfg, Eigen::Vector2d::Zero());
  WriteHdaProducts(a.out, r, L, cfg);
  spdlog::info("terrain truth: {} x {} cells at {} m, a {} m footprint: {}", g.cols, g.rows,
               a.spacing_m, a.footprint_m, HdaStatusToString(r.status));
  std::printf("%s\n", (std::filesystem::path(a.out) / "result.json").c_str());
}

void RunFeatures(const FeaturesArgs& a) {
  const Region reg = ParseRegion(a.center, a.size_m);
  if (!(a.d_min_m > 0)) throw UsageError("--d-min-m must be > 0");
  const auto world = OpenWorld(a.world);
  std::string csv =
      "kind,layer,lat_deg,lon_deg,x_m,y_m,diameter_m,depth_m,rim_height_m,height_m,tau\n";
  int64_t craters = 0, rocks = 0, layers = 0;
  constexpr int64_t kMaxFeatures = 5'000'000;
  for (int i = 0; i < world->num_layers(); ++i) {
    const auto* detail = dynamic_cast<const WorldDetailTerrain*>(&world->layer(i));
    if (!detail) continue;
    ++layers;
    const WorldDetail& w = detail->detail();
    const Eigen::Vector2d c = w.projection().Forward(reg.lat_rad, reg.lon_rad);
    const double x0 = c.x() - 0.5 * reg.size_east_m, x1 = c.x() + 0.5 * reg.size_east_m;
    const double y0 = c.y() - 0.5 * reg.size_north_m, y1 = c.y() + 0.5 * reg.size_north_m;
    const std::vector<Crater> cr = w.CratersIn(x0, x1, y0, y1, a.d_min_m);
    const std::vector<Rock> rk = w.RocksIn(x0, x1, y0, y1, a.d_min_m);
    if (craters + rocks + static_cast<int64_t>(cr.size() + rk.size()) > kMaxFeatures) {
      throw UsageError(
          fmt::format("more than {} features in the region; ask a smaller --size-m or a "
                      "larger --d-min-m",
                      kMaxFeatures));
    }
    auto latlon = [&](double x, double y) {
      double lat = 0, lon = 0;
      w.projection().Inverse(x, y, &lat, &lon);
      return std::pair{lat * kRadToDeg, lon * kRadToDeg};
    };
    for (const Crater& q : cr) {
      const auto [lat, lon] = latlon(q.x_m, q.y_m);
      csv +=
          fmt::format("crater,{},{:.9f},{:.9f},{:.3f},{:.3f},{:.4f},{:.4f},{:.4f},,{:.5f}\n", i + 1,
                      lat, lon, q.x_m, q.y_m, q.diameter_m, q.depth_m, q.rim_height_m, q.tau);
    }
    for (const Rock& q : rk) {
      const auto [lat, lon] = latlon(q.x_m, q.y_m);
      csv += fmt::format("rock,{},{:.9f},{:.9f},{:.3f},{:.3f},{:.4f},,,{:.4f},\n", i + 1, lat, lon,
                         q.x_m, q.y_m, q.diameter_m, q.height_m);
    }
    craters += static_cast<int64_t>(cr.size());
    rocks += static_cast<int64_t>(rk.size());
  }
  if (layers == 0) {
    throw ConfigError(
        a.world, 0, "terrain.layers",
        "the world has no detail layer (terrain.layers[].detail) to list features of");
  }
  WriteFileAtomically(a.out, csv);
  spdlog::info("terrain features: wrote {} ({} craters, {} rocks of D >= {} m)", a.out, craters,
               rocks, a.d_min_m);
  std::printf("{\"craters\": %lld, \"rocks\": %lld}\n", static_cast<long long>(craters),
              static_cast<long long>(rocks));
}

void RunGenerate(const GenerateArgs& a) {
  if (HasTerrainKey(a.config)) return RunGenerateWorld(a);
  if (!a.center.empty() || !a.size_m.empty() || a.spacing_m > 0) {
    throw UsageError("--center, --size-m and --spacing-m apply to a world (a `terrain:` config); " +
                     a.config + " is a procedural terrain config with its own region");
  }
  const ProceduralTerrainConfig cfg = LoadProceduralTerrainConfigFile(a.config);
  spdlog::info(
      "terrain generate: {:.0f} x {:.0f} m at {:.4g} m around ({:.6f}, {:.6f}) deg, seed {}",
      cfg.size_east_m, cfg.size_north_m, cfg.resolution_m, cfg.site_lat_rad * kRadToDeg,
      cfg.site_lon_rad * kRadToDeg, cfg.seed);
  ProceduralTerrain t;
  try {
    t = GenerateProceduralTerrain(cfg, LogProgress());
  } catch (const std::invalid_argument& e) {
    throw ConfigError(a.config, 0, "", e.what());
  }
  DemWriteOptions opt;
  opt.metadata["TRNSIM_SOURCE"] = "trnsim terrain generate " + a.config;
  opt.metadata["TRNSIM_SEED"] = std::to_string(cfg.seed);
  opt.metadata["TRNSIM_CRATERS"] = std::to_string(t.craters.size());
  opt.metadata["TRNSIM_ROCKS"] = std::to_string(t.rocks.size());
  WriteDem(t.raster, a.out, opt);
  spdlog::info("terrain generate: wrote {} ({} x {} posts, {} craters, {} rocks)", a.out,
               t.raster.cols(), t.raster.rows(), t.craters.size(), t.rocks.size());
}

bool IsYaml(const std::filesystem::path& p) {
  const std::string e = p.extension().string();
  return e == ".yaml" || e == ".yml";
}

std::unique_ptr<TerrainSource> OpenTerrain(const std::string& path, Interpolation interp) {
  if (IsYaml(path)) {
    const ConfigNode root = ConfigNode::LoadFile(path);
    try {
      if (root.Has("terrain")) return MakeTerrainStack(LoadTerrainStackConfigFile(path));
      return MakeProceduralTerrainSource(LoadProceduralTerrainConfig(root), interp);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(path, 0, "", e.what());
    }
  }
  DemConfig cfg;
  cfg.path = path;
  cfg.interpolation = interp;
  return LoadDem(cfg);
}

void RunQuery(const QueryArgs& a) {
  if (!(a.lat_deg >= -90.0 && a.lat_deg <= 90.0))
    throw UsageError("--lat must be in [-90, 90] deg");
  if (!std::isfinite(a.lon_deg)) throw UsageError("--lon must be a finite number of degrees");
  Interpolation interp;
  try {
    interp = StringToInterpolation(a.interp);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--interp: ") + e.what());
  }
  const auto terrain = OpenTerrain(a.dem, interp);
  const double lat = a.lat_deg * kDegToRad, lon = WrapLongitude(a.lon_deg * kDegToRad);
  if (!terrain->Covers(lat, lon)) {
    const GeoBox b = terrain->bounds();
    char buf[200];
    std::snprintf(
        buf, sizeof buf,
        "point (%.6f, %.6f) deg lies outside the DEM (lat [%.6f, %.6f], lon [%.6f, %.6f] deg)",
        a.lat_deg, a.lon_deg, b.lat_min_rad * kRadToDeg, b.lat_max_rad * kRadToDeg,
        b.lon_min_rad * kRadToDeg, b.lon_max_rad * kRadToDeg);
    throw DataError(a.dem, buf);
  }
  const double h = terrain->CalcHeight(lat, lon);
  if (!std::isfinite(h)) throw DataError(a.dem, "no data at the point (a hole in the DEM)");
  const Eigen::Vector3d n = terrain->CalcNormalEnu(lat, lon);
  const double slope_deg = std::acos(std::clamp(n.z(), -1.0, 1.0)) * kRadToDeg;
  nlohmann::ordered_json j;
  j["height_m"] = h;
  j["slope_deg"] = slope_deg;
  j["reference"] = "ellipsoid";
  std::printf("%s\n", j.dump().c_str());
}

}  // namespace

void AddTerrainCommand(CliCommand& app) {
  CliCommand* terrain = app.add_subcommand(
      "terrain", "Procedural terrain generation and DEM queries (heights above the ellipsoid)");
  terrain->require_subcommand(1);

  auto gen = std::make_shared<GenerateArgs>();
  CliCommand* g = terrain->add_subcommand(
      "generate", "Generate procedural terrain from a YAML config and write it as a GeoTIFF");
  g->add_option("config", gen->config,
                "Procedural terrain config (e.g. data/terrain/procedural_site.yaml) or a world "
                "(a `terrain:` stack, e.g. data/terrain/world_nominal.yaml)")
      ->required();
  g->add_option("--out", gen->out,
                "Output GeoTIFF (float32, lat/lon degrees, heights above the ellipsoid)")
      ->required();
  g->add_option("--center", gen->center, "World only: region centre LAT,LON [deg]");
  g->add_option("--size-m", gen->size_m, "World only: region size E,N [m]");
  g->add_option("--spacing-m", gen->spacing_m, "World only: post spacing [m]");
  g->callback([gen] { RunGenerate(*gen); });

  auto fa = std::make_shared<FeaturesArgs>();
  CliCommand* f = terrain->add_subcommand(
      "features", "Write the craters and rocks of a world's detail layers in a region as CSV");
  f->add_option("world", fa->world, "World (a `terrain:` stack with detail layers)")->required();
  f->add_option("--center", fa->center, "Region centre LAT,LON [deg]")->required();
  f->add_option("--size-m", fa->size_m, "Region size E,N [m] (in the detail's plane)")->required();
  f->add_option("--d-min-m", fa->d_min_m, "Smallest diameter listed [m]")->capture_default_str();
  f->add_option("--out", fa->out, "Output CSV")->required();
  f->callback([fa] { RunFeatures(*fa); });

  auto ta = std::make_shared<TruthArgs>();
  CliCommand* t = terrain->add_subcommand(
      "truth",
      "Slope and roughness truth of a world at a footprint: the hazard products (hazard, slope, "
      "roughness, cost GeoTIFFs, result.json with the truly safest site) of its heights");
  t->add_option("world", ta->world, "World (a `terrain:` stack, e.g. with detail layers)")
      ->required();
  t->add_option("--center", ta->center, "Region centre LAT,LON [deg]")->required();
  t->add_option("--size-m", ta->size_m, "Region size E,N [m]")->required();
  t->add_option("--spacing-m", ta->spacing_m, "Grid spacing [m], 0.02 to 1")->capture_default_str();
  t->add_option("--footprint-m", ta->footprint_m, "Footprint diameter [m]")->capture_default_str();
  t->add_option("--max-slope-deg", ta->max_slope_deg, "Slope limit [deg]")->capture_default_str();
  t->add_option("--max-roughness-m", ta->max_roughness_m, "Roughness limit [m]")
      ->capture_default_str();
  t->add_option("--out", ta->out, "Output folder")->required();
  t->callback([ta] { RunTruth(*ta); });

  auto q = std::make_shared<QueryArgs>();
  CliCommand* qc = terrain->add_subcommand(
      "query",
      "Print {\"height_m\", \"slope_deg\", \"reference\"} of a DEM at a point as one JSON line");
  qc->add_option(
        "dem", q->dem,
        "DEM raster (PDS3 .LBL, GeoTIFF, ISIS3 .cub), procedural config or terrain stack (.yaml)")
      ->required();
  qc->add_option("--lat", q->lat_deg, "Geodetic latitude [deg]")->required();
  qc->add_option("--lon", q->lon_deg, "East longitude [deg]")->required();
  qc->add_option("--interp", q->interp, "Interpolation: bilinear or bicubic")
      ->capture_default_str();
  qc->callback([q] { RunQuery(*q); });
}

}  // namespace trnsim::apps
