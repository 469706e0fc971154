// trnsim lidar: flash-LIDAR frames of a DEM from a pose in the site's landing
// frame, or along a scenario's trajectory.
//
//   trnsim lidar --dem DEM.tif [--site LAT,LON] --pose "x y z roll pitch yaw"
//                --sensor data/sensors/flash_lidar.yaml [--seed N] [--time-s T] --out DIR
//   trnsim lidar --scenario S.yaml --times T1,T2,... [--sensor YAML] --out DIR
//                (noise from the scenario's seed and the stream "lidar_capture")
//
// The pose is X_LS, the sensor frame S in the landing frame L at the site
// (origin on the ellipsoid at LAT,LON, default the DEM's centre; x East, y
// North, z Up): position in metres and roll, pitch, yaw in degrees with
// R_LS = RotationFromRollPitchYaw(roll, pitch, yaw) * R_LN (core/frames.h:
// Rz(yaw) Ry(pitch) Rx(roll), about L's axes), where R_LN is the all-zero
// pose: boresight (S z) straight down, image x (S x, columns) along East,
// image y (S y, rows) along South. Positive roll tilts the boresight toward
// North, positive pitch toward West, yaw turns the image about the vertical
// (render/scene_renderer.h MakeViewPoseInL; the camera's `trnsim render` uses
// the same convention). A single frame writes DIR/range.tif, range_preview.png,
// cloud_S.pcd, cloud_M.pcd (+ .ply) and frame.json (sensors/lidar_io.h).
//
// Along a scenario the descent is flown with the scenario runner (its run
// folder in DIR/run) and a flash-LIDAR model captures a frame at the first
// 0.1 s tick at or after each requested time, from the truth state there,
// looking nadir (sim/lidar_models.h): DIR/frame_0000, DIR/frame_0001, ...

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "core/errors.h"
#include "core/frames.h"
#include "core/output.h"
#include "core/rng.h"
#include "env/dem.h"
#include "render/embree_scene.h"
#include "render/scene_renderer.h"
#include "sensors/flash_lidar.h"
#include "sensors/lidar_io.h"
#include "sim/run.h"
#include "sim/scenario.h"

namespace trnsim::apps {

namespace {

struct LidarArgs {
  std::string dem;
  std::string terrain;
  std::string site;
  std::string pose;
  std::string sensor = "data/sensors/flash_lidar.yaml";
  uint64_t seed = 1;
  double time_s = 0.0;
  std::string scenario;
  std::string times;
  std::string out;
};

// Throws when no pixel direction of the sensor points below the local horizontal.
void CheckSeesGround(const FlashLidar& lidar, const Pose& X_MS, const Eigen::Vector3d& up_M,
                     const std::string& sensor_path) {
  const FlashLidarConfig& c = lidar.config();
  double best = -1.0;
  for (int i : {0, c.rows / 2, c.rows - 1}) {
    for (int j : {0, c.cols / 2, c.cols - 1}) {
      best = std::max(best, -up_M.dot(X_MS.linear() * lidar.CalcPixelDirection(i, j)));
    }
  }
  if (best <= 0.0) {
    const double off_nadir =
        std::acos(std::clamp(-up_M.dot(X_MS.linear().col(2)), -1.0, 1.0)) * kRadToDeg;
    throw ConfigError(sensor_path, 0, "fov_deg",
                      fmt::format("the sensor cannot see the ground: its boresight is {:.1f} deg "
                                  "from nadir and the field of view ({:.1f} x {:.1f} deg) lies "
                                  "wholly above the horizon",
                                  off_nadir, c.fov_x_rad * kRadToDeg, c.fov_y_rad * kRadToDeg));
  }
}

void LidarSingle(const LidarArgs& a) {
  if (a.pose.empty()) {
    throw UsageError("--pose \"x y z roll pitch yaw\" is required with --dem or --terrain");
  }
  const Pose X_LS = ParseViewPose(a.pose);
  const FlashLidarConfig cfg = LoadFlashLidarConfigFile(a.sensor);
  const bool world = !a.terrain.empty();
  std::string site = a.site;
  const std::string terrain_path = world ? a.terrain : a.dem;
  std::unique_ptr<TerrainSource> dem;
  if (world) {
    dem = OpenWorld(a.terrain, &site);
  } else {
    dem = LoadDem(a.dem);
  }
  const LandingFrame L = ResolveSite(*dem, terrain_path, site);
  const double lat = L.lat_rad(), lon = L.lon_rad();
  const Pose X_MS = L.X_ML() * X_LS;
  const Geodetic g_s = Ellipsoid::Moon().CalcGeodetic(X_MS.translation());
  if (!dem->Covers(g_s.lat_rad, g_s.lon_rad)) {
    throw ConfigError("--pose", 0, "pose", "the sensor is outside the DEM's coverage");
  }
  const double h = dem->CalcHeightAboveTerrain(X_MS.translation());
  if (!std::isfinite(h)) {
    spdlog::warn("lidar: the DEM has no data right below the sensor");
  } else if (h <= 0.0) {
    throw ConfigError("--pose", 0, "pose",
                      fmt::format("the sensor is {:.2f} m below the terrain", -h));
  }
  FlashLidar lidar(cfg, RngStreams(a.seed, 0).Stream(cfg.name));
  const Geodetic g = Ellipsoid::Moon().CalcGeodetic(X_MS.translation());
  CheckSeesGround(lidar, X_MS, Ellipsoid::Moon().CalcNormal(g.lat_rad, g.lon_rad), a.sensor);

  spdlog::info(
      "lidar: {} ({:.3g} m posts), site ({:.5f}, {:.5f}) deg, sensor {:.1f} m above the "
      "terrain",
      dem->description(), dem->resolution_m(), lat * kRadToDeg, lon * kRadToDeg, h);
  // A world is drawn at the frame's resolution (apps/cli_util.h); a DEM's
  // scene holds the posts the frame can see (the field widened by the beam's
  // half divergence, 2 % more; no sun).
  EmbreeSceneConfig scene_cfg;
  const double half_x = 0.5 * (cfg.fov_x_rad + cfg.beam_divergence_rad);
  const double half_y = 0.5 * (cfg.fov_y_rad + cfg.beam_divergence_rad);
  if (!world && std::max(half_x, half_y) < 80.0 * kDegToRad) {
    SceneViewCrop v;
    v.p_MC_M = X_MS.translation();
    v.R_MC = X_MS.linear();
    const double tx = 1.02 * std::tan(half_x), ty = 1.02 * std::tan(half_y);
    v.tan_x_min = -tx;
    v.tan_x_max = tx;
    v.tan_y_min = -ty;
    v.tan_y_max = ty;
    scene_cfg.view_crop = v;
  }
  const EmbreeScene scene(
      *dem,
      world ? PlanFrameScene(*dem, L, X_LS.translation(), h, 0.5 * cfg.fov_x_rad, cfg.cols)
            : PlanSceneLayers(*dem, L, {}),
      scene_cfg);
  if (scene.stats().hole_cells > 0) {
    spdlog::warn(
        "lidar: the DEM has {} cells with no data; pixels that land there return "
        "nothing (NaN in range.tif, absent from the clouds)",
        scene.stats().hole_cells);
  }
  const FlashLidarFrame f = lidar.CalcFrameAt(X_MS, SimTime::FromSeconds(a.time_s), scene);
  if (f.valid_count() == 0) {
    throw DataError(terrain_path, fmt::format("no pixel returned: the terrain in view is beyond "
                                              "max_range_m = {} m, outside the DEM or a hole",
                                              cfg.max_range_m));
  }
  FrameMetadata meta;
  meta.X_LS = X_LS;
  meta.site_lat_rad = lat;
  meta.site_lon_rad = lon;
  meta.seed = a.seed;
  meta.terrain = dem->description();
  WriteFlashLidarFrame(a.out, f, lidar, meta);
  const int n = f.rows * f.cols;
  spdlog::info("lidar: {} of {} pixels returned ({} no return) into {}", f.valid_count(), n,
               n - f.valid_count(), a.out);
  std::printf("%s\n", (std::filesystem::path(a.out) / "frame.json").c_str());
}

void LidarAlongScenario(const LidarArgs& a) {
  if (a.times.empty()) throw UsageError("--times T1,T2,... is required with --scenario");
  std::vector<double> times = ParseNumbers(a.times, "--times", 0);
  for (size_t i = 1; i < times.size(); ++i) {
    if (!(times[i] > times[i - 1])) throw UsageError("--times must increase");
  }
  ScenarioConfig sc = LoadScenarioFile(a.scenario);
  LoadFlashLidarConfigFile(a.sensor);  // bad sensor files fail before the flight
  const std::filesystem::path dir = std::filesystem::absolute(a.out);
  const std::filesystem::path sensor = std::filesystem::absolute(a.sensor);
  std::string yaml = sc.sensors ? sc.sensors->Dump() + "\n" : std::string();
  if (yaml == "{}\n" || yaml == "null\n") yaml.clear();
  std::string list;
  for (double t : times) list += std::string(list.empty() ? "" : ", ") + FormatDouble(t);
  yaml += fmt::format(
      "lidar_capture:\n  type: flash_lidar\n  sensor: \"{}\"\n  times_s: [{}]\n"
      "  max_frames: {}\n  output_dir: \"{}\"\n",
      sensor.string(), list, times.size(), dir.string());
  sc.sensors = ConfigNode::LoadString(yaml, sc.source + " (sensors + lidar capture)",
                                      std::filesystem::path(sc.source).parent_path());
  spdlog::info("lidar: flying {} and capturing {} frames (run folder {})", a.scenario, times.size(),
               (dir / "run").string());
  RunScenario(sc, dir / "run");
  int frames = 0;
  while (std::filesystem::exists(dir / fmt::format("frame_{:04d}", frames) / "frame.json"))
    ++frames;
  if (frames < static_cast<int>(times.size())) {
    spdlog::warn("lidar: {} of {} frames captured (the flight ended before the later times)",
                 frames, times.size());
  }
  spdlog::info("lidar: {} frames in {}", frames, dir.string());
}

}  // namespace

void AddLidarCommand(CliCommand& app) {
  auto args = std::make_shared<LidarArgs>();
  CliCommand* cmd = app.add_subcommand(
      "lidar", "Flash-LIDAR frames (Embree ray casting) of a DEM from a pose, or along a scenario");
  cmd->add_option("--dem", args->dem, "DEM (GeoTIFF, PDS, ISIS3)")->check_existing_file();
  cmd->add_option("--terrain", args->terrain,
                  "World (a `terrain:` stack YAML, e.g. data/terrain/world_nominal.yaml; detail "
                  "drawn at the frame's resolution)")
      ->check_existing_file();
  cmd->add_option("--site", args->site, "Landing-frame origin LAT,LON [deg] (default: DEM centre)");
  cmd->add_option("--pose", args->pose,
                  "Sensor pose X_LS \"x y z roll pitch yaw\" (m ENU, deg; zeros look straight "
                  "down, image x East)");
  cmd->add_option("--sensor", args->sensor, "Flash-LIDAR YAML")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Noise seed")->capture_default_str();
  cmd->add_option("--time-s", args->time_s, "Time stamp of the frame [s]")->capture_default_str();
  cmd->add_option("--scenario", args->scenario, "Scenario YAML (frames along its trajectory)")
      ->check_existing_file();
  cmd->add_option("--times", args->times, "Frame times [s since the epoch], comma separated");
  cmd->add_option("--out", args->out, "Output folder")->required();
  cmd->callback([args] {
    if (!args->scenario.empty()) {
      if (!args->dem.empty() || !args->terrain.empty()) {
        throw UsageError("give one of --dem, --terrain or --scenario");
      }
      LidarAlongScenario(*args);
      return;
    }
    if (!args->dem.empty() && !args->terrain.empty()) {
      throw UsageError("give either --dem or --terrain, not both");
    }
    if (args->dem.empty() && args->terrain.empty()) {
      throw UsageError("give --dem DEM or --terrain WORLD (single frame) or --scenario S --times");
    }
    LidarSingle(*args);
  });
}

}  // namespace trnsim::apps
