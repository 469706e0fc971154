// trnsim terrain: generate procedural terrain, query a DEM.
//
//   trnsim terrain generate CONFIG.yaml --out DEM.tif
//   trnsim terrain query DEM --lat D --lon D [--interp bilinear|bicubic]
//
// generate reads a procedural terrain config (data/terrain/procedural_site.yaml)
// and writes a float32 GeoTIFF in the Moon's geographic coordinates (heights
// above the simulation ellipsoid), atomically. query prints one JSON line
//   {"height_m": ..., "slope_deg": ..., "reference": "ellipsoid"}
// with the height above the simulation's ellipsoid and the slope from the
// surface normal. DEM is any raster GDAL reads (PDS3 .LBL, GeoTIFF, ISIS3 .cub),
// a procedural config (.yaml, generated in memory) or a terrain stack config
// (.yaml with a top-level `terrain:` mapping).

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "apps/commands.h"
#include "core/config.h"
#include "core/errors.h"
#include "core/log.h"
#include "env/dem.h"
#include "env/procedural.h"
#include "env/terrain_stack.h"

namespace trnsim::apps {
namespace {

struct GenerateArgs {
  std::string config;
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

void RunGenerate(const GenerateArgs& a) {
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
                "Procedural terrain config (e.g. data/terrain/procedural_site.yaml)")
      ->required();
  g->add_option("--out", gen->out,
                "Output GeoTIFF (float32, lat/lon degrees, heights above the ellipsoid)")
      ->required();
  g->callback([gen] { RunGenerate(*gen); });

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
