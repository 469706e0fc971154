// trnsim trn: terrain-relative navigation tools.
//
//   trnsim trn register --map MAP.(png|tif|pgm) --image IMG.(png|tif|pgm)
//                       [--method orb|akaze|sift|ncc|auto] [--prior-px X,Y --prior-sigma-px S]
//                       [--out RESULT.json]
//   trnsim trn map --terrain world.yaml|DEM --center LAT,LON --size-m E,N --gsd-m 12
//                  --sun-az A --sun-el E [--camera CAM.yaml] --out MAPDIR
//   trnsim trn map --dem DEM.tif --ortho IMAGE --out MAPDIR   (a user's orthoimage on the DEM's
//   grid) trnsim trn fix --map MAPDIR --image IMG --frame IMG.json [--method ...]
//                  [--prior-sigma-m S] [--out FIX.json]
//
// register prints (and writes with --out) the registration summary as JSON
// (trn/registration.h); a failed registration is a result (status "failed"
// and its reason, exit code 0), not an error. map renders the map database
// (trn/map_database.h) with the photometry of the camera YAML. fix registers
// a camera frame against a map database, starting from the pose in its
// frame.json (written by trnsim render or a run), and prints the camera
// position in L and M with its covariance (trn/position_fix.h).

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>
#include <string>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "core/config.h"
#include "core/errors.h"
#include "core/output.h"
#include "env/dem.h"
#include "env/procedural.h"
#include "env/terrain_stack.h"
#include "sensors/camera.h"
#include "trn/map_database.h"
#include "trn/position_fix.h"
#include "trn/registration.h"

namespace trnsim::apps {
namespace {

struct RegisterArgs {
  std::string map;
  std::string image;
  std::string method = "auto";
  std::string prior_px;
  std::optional<double> prior_sigma_px;
  std::string out;
};

void RunRegister(const RegisterArgs& a) {
  trn::RegistrationConfig cfg;
  cfg.method = trn::StringToRegistrationMethod(a.method);
  trn::RegistrationPrior prior;
  if (!a.prior_px.empty() || a.prior_sigma_px) {
    if (a.prior_px.empty() || !a.prior_sigma_px) {
      throw UsageError("--prior-px X,Y and --prior-sigma-px S go together");
    }
    const std::vector<double> p = ParseNumbers(a.prior_px, "--prior-px", 2);
    if (!(*a.prior_sigma_px > 0)) throw UsageError("--prior-sigma-px must be > 0");
    prior.has_center = true;
    prior.center_in_map_px = {p[0], p[1]};
    prior.center_sigma_px = *a.prior_sigma_px;
  }
  trn::ImageRegistrar reg(trn::LoadGrayImage(a.map), cfg);
  const trn::RegistrationResult r = reg.Register(trn::LoadGrayImage(a.image), prior);
  spdlog::info("trn register: {}", r.BriefReport());
  const std::string json = r.ToJson();
  if (!a.out.empty()) WriteFileAtomically(a.out, json);
  std::fputs(json.c_str(), stdout);
}

bool IsYaml(const std::filesystem::path& p) {
  const std::string e = p.extension().string();
  return e == ".yaml" || e == ".yml";
}

// A terrain stack (a .yaml with a `terrain:` mapping, e.g. a scenario's world),
// a procedural config (.yaml) or a DEM.
std::unique_ptr<TerrainSource> OpenMapTerrain(const std::string& path) {
  if (IsYaml(path)) {
    const ConfigNode root = ConfigNode::LoadFile(path);
    try {
      if (root.Has("terrain")) return MakeTerrainStack(LoadTerrainStackConfigFile(path));
      return MakeProceduralTerrainSource(LoadProceduralTerrainConfig(root));
    } catch (const std::invalid_argument& e) {
      throw ConfigError(path, 0, "", e.what());
    }
  }
  return LoadDem(path);
}

struct MapArgs {
  std::string terrain;
  std::string center;
  std::string size_m;
  double gsd_m = 12.0;
  double sun_az_deg = 90.0;
  double sun_el_deg = 20.0;
  std::string camera = "data/sensors/nav_camera.yaml";
  bool no_shadows = false;
  std::string dem;  ///< with ortho: a user's DEM and orthoimage
  std::string ortho;
  std::string out;
};

// A map database from a user's DEM and an orthoimage on the DEM's grid.
void RunMapFromOrtho(const MapArgs& a) {
  if (!a.terrain.empty() || !a.size_m.empty() || !a.center.empty()) {
    throw UsageError("--dem/--ortho take the grid from the DEM: no --terrain, --size-m, --center");
  }
  const std::unique_ptr<RasterTerrain> dem = LoadDem(a.dem);
  const GeoRaster* r = dem->ellipsoidal_raster();
  if (r == nullptr) {
    throw DataError(a.dem,
                    "a map DEM must hold heights above the simulation ellipsoid on "
                    "geodetic posts (resample it first, e.g. trnsim trn map --terrain)");
  }
  const trn::GrayImage img = trn::LoadGrayImage(a.ortho);
  if (img.width != r->cols() || img.height != r->rows()) {
    throw DataError(a.ortho, fmt::format("orthoimage is {} x {} px, the DEM {} x {} posts",
                                         img.width, img.height, r->cols(), r->rows()));
  }
  GeoRaster ortho(r->grid());
  ortho.mutable_data() = img.pixels;
  ortho.Update();
  const GeoGrid& g = r->grid();
  trn::MapConfig c;
  c.center_lat_rad = g.lat_of_row(0.5 * (g.rows - 1));
  c.center_lon_rad = g.lon_of_col(0.5 * (g.cols - 1));
  const LandingFrame L(c.center_lat_rad, c.center_lon_rad);
  const Eigen::Vector3d e0 =
      L.ToL(Ellipsoid::Moon().CalcCartesian({c.center_lat_rad, g.lon_of_col(0), 0}));
  const Eigen::Vector3d e1 =
      L.ToL(Ellipsoid::Moon().CalcCartesian({c.center_lat_rad, g.lon_of_col(g.cols - 1), 0}));
  c.gsd_m = (e1 - e0).norm() / (g.cols - 1);
  c.size_east_m = c.gsd_m * g.cols;
  c.size_north_m = c.gsd_m * g.rows;
  c.sun_azimuth_rad = a.sun_az_deg * kDegToRad;
  c.sun_elevation_rad = a.sun_el_deg * kDegToRad;
  c.photometry = LoadCameraConfigFile(ResolveShippedData(a.camera)).photometry;
  const trn::MapDatabase map(c, std::move(ortho), *r,
                             "orthoimage " + a.ortho + " on DEM " + dem->description());
  trn::WriteMapDatabase(map, a.out);
  std::printf("%s\n", (std::filesystem::path(a.out) / "map.json").c_str());
}

void RunMap(const MapArgs& a) {
  if (!a.dem.empty() || !a.ortho.empty()) {
    if (a.dem.empty() || a.ortho.empty()) throw UsageError("--dem and --ortho go together");
    RunMapFromOrtho(a);
    return;
  }
  if (a.terrain.empty()) throw UsageError("give --terrain, or --dem and --ortho");
  if (a.size_m.empty()) throw UsageError("--size-m E,N is required with --terrain");
  const std::unique_ptr<TerrainSource> terrain = OpenMapTerrain(a.terrain);
  trn::MapConfig c;
  if (a.center.empty()) {
    const GeoBox b = terrain->bounds();
    if (b.global) throw UsageError("--center LAT,LON is required for a global terrain");
    c.center_lat_rad = 0.5 * (b.lat_min_rad + b.lat_max_rad);
    c.center_lon_rad = WrapLongitude(0.5 * (b.lon_min_rad + b.lon_max_rad));
  } else {
    const std::vector<double> ll = ParseNumbers(a.center, "--center", 2);
    c.center_lat_rad = ll[0] * kDegToRad;
    c.center_lon_rad = ll[1] * kDegToRad;
  }
  const std::vector<double> size = ParseNumbers(a.size_m, "--size-m", 2);
  c.size_east_m = size[0];
  c.size_north_m = size[1];
  c.gsd_m = a.gsd_m;
  c.sun_azimuth_rad = a.sun_az_deg * kDegToRad;
  c.sun_elevation_rad = a.sun_el_deg * kDegToRad;
  c.shadows = !a.no_shadows;
  c.photometry = LoadCameraConfigFile(ResolveShippedData(a.camera)).photometry;
  try {
    c.Validate();
  } catch (const ConfigError& e) {
    throw ConfigError("--" + e.key(), 0, e.key(), e.message());
  }
  spdlog::info("trn map: {} x {} px at {} m of {}", std::lround(c.size_east_m / c.gsd_m),
               std::lround(c.size_north_m / c.gsd_m), c.gsd_m, terrain->description());
  const trn::MapDatabase map = trn::RenderMapDatabase(*terrain, c);
  trn::WriteMapDatabase(map, a.out);
  std::printf("%s\n", (std::filesystem::path(a.out) / "map.json").c_str());
}

struct FixArgs {
  std::string map;
  std::string image;
  std::string frame;
  std::string method = "auto";
  double prior_sigma_m = 300.0;
  std::string prior_offset_m;
  std::string out;
};

void RunFix(const FixArgs& a) {
  const trn::MapDatabase map = trn::ReadMapDatabase(a.map);
  const trn::FrameSidecar frame = trn::ReadFrameSidecar(a.frame);
  const trn::GrayImage image = trn::LoadGrayImage(a.image);
  if (image.width != frame.camera.width || image.height != frame.camera.height) {
    throw DataError(a.image,
                    fmt::format("image is {} x {} px, {} says {} x {}", image.width, image.height,
                                a.frame, frame.camera.width, frame.camera.height));
  }
  trn::FixConfig cfg;
  cfg.registration.method = trn::StringToRegistrationMethod(a.method);
  cfg.prior_sigma_m = a.prior_sigma_m;
  try {
    cfg.Validate();
  } catch (const ConfigError& e) {
    throw ConfigError("--prior-sigma-m", 0, e.key(), e.message());
  }
  const LandingFrame L(frame.site_lat_rad, frame.site_lon_rad);
  Pose X_MC = frame.X_MC;
  if (!a.prior_offset_m.empty()) {
    const std::vector<double> d = ParseNumbers(a.prior_offset_m, "--prior-offset-m", 3);
    X_MC.translation() += L.R_ML() * Eigen::Vector3d(d[0], d[1], d[2]);
  }
  trn::PositionFixer fixer(map, cfg);
  const trn::PositionFix fix = fixer.CalcFix(image, frame.camera, X_MC);
  if (fix.valid) {
    const Eigen::Vector3d p = L.ToL(fix.p_MC_M);
    spdlog::info("trn fix: camera at ({:.1f}, {:.1f}, {:.1f}) m in L, {}", p.x(), p.y(), p.z(),
                 fix.registration.BriefReport());
  } else {
    spdlog::info("trn fix: failed: {}", fix.reason);
  }
  const std::string json = fix.ToJson(L, X_MC.translation());
  if (!a.out.empty()) WriteFileAtomically(a.out, json);
  std::fputs(json.c_str(), stdout);
}

}  // namespace

void AddTrnCommand(CliCommand& app) {
  CliCommand* trn = app.add_subcommand(
      "trn", "Terrain-relative navigation: map database, image-to-map registration, fixes");
  trn->require_subcommand(1);

  auto ra = std::make_shared<RegisterArgs>();
  CliCommand* reg = trn->add_subcommand(
      "register", "Register an image to a map image; prints the homography and a summary (JSON)");
  reg->add_option("--map", ra->map, "Map image (PNG, TIFF, PGM; 8/16-bit grey)")
      ->required()
      ->check_existing_file();
  reg->add_option("--image", ra->image, "Image to register (PNG, TIFF, PGM)")
      ->required()
      ->check_existing_file();
  reg->add_option("--method", ra->method, "orb, akaze, sift, ncc or auto")
      ->capture_default_str()
      ->check_member({"orb", "akaze", "sift", "ncc", "auto"});
  reg->add_option("--prior-px", ra->prior_px, "Prior image centre in the map X,Y [px]");
  reg->add_option("--prior-sigma-px", ra->prior_sigma_px, "1-sigma of the prior centre [px]");
  reg->add_option("--out", ra->out, "Also write the JSON here");
  reg->callback([ra] { RunRegister(*ra); });

  auto ma = std::make_shared<MapArgs>();
  CliCommand* map = trn->add_subcommand(
      "map", "Render a map database (orthoimage + DEM, GeoTIFF + map.json) of a terrain");
  map->add_option("--terrain", ma->terrain,
                  "Terrain: world/stack YAML (`terrain:`), procedural YAML or a DEM")
      ->check_existing_file();
  map->add_option("--dem", ma->dem, "Instead of --terrain: a DEM (heights above the ellipsoid)")
      ->check_existing_file();
  map->add_option("--ortho", ma->ortho, "With --dem: an orthoimage on the DEM's grid")
      ->check_existing_file();
  map->add_option("--center", ma->center, "Map centre LAT,LON [deg] (default: the terrain's)");
  map->add_option("--size-m", ma->size_m, "Map size E,N [m] (with --terrain)");
  map->add_option("--gsd-m", ma->gsd_m, "Ground sample distance [m/px]")->capture_default_str();
  map->add_option("--sun-az", ma->sun_az_deg, "Sun azimuth [deg from North toward East]")
      ->capture_default_str();
  map->add_option("--sun-el", ma->sun_el_deg, "Sun elevation [deg]")->capture_default_str();
  map->add_option("--camera", ma->camera, "Camera YAML (its photometry)")->capture_default_str();
  map->add_flag("--no-shadows", ma->no_shadows, "Do not cast shadows");
  map->add_option("--out", ma->out, "Output MAPDIR")->required();
  map->callback([ma] { RunMap(*ma); });

  auto fa = std::make_shared<FixArgs>();
  CliCommand* fix = trn->add_subcommand(
      "fix", "Camera position fix (L and M, with covariance) of a frame against a map database");
  fix->add_option("--map", fa->map, "MAPDIR written by trnsim trn map")->required();
  fix->add_option("--image", fa->image, "Camera frame image")->required()->check_existing_file();
  fix->add_option("--frame", fa->frame, "The frame's JSON sidecar (pose prior, intrinsics)")
      ->required()
      ->check_existing_file();
  fix->add_option("--method", fa->method, "orb, akaze, sift, ncc or auto")
      ->capture_default_str()
      ->check_member({"orb", "akaze", "sift", "ncc", "auto"});
  fix->add_option("--prior-sigma-m", fa->prior_sigma_m, "Horizontal 1-sigma of the prior [m]")
      ->capture_default_str();
  fix->add_option("--prior-offset-m", fa->prior_offset_m,
                  "Offset E,N,U [m] added to the frame's pose as the prior");
  fix->add_option("--out", fa->out, "Also write the JSON here");
  fix->callback([fa] { RunFix(*fa); });
}

}  // namespace trnsim::apps
