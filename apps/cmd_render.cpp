// trnsim render: camera frames of a DEM from a pose in the site's landing
// frame, or along a scenario's trajectory.
//
//   trnsim render --dem DEM.tif [--site LAT,LON] --pose "x y z roll pitch yaw"
//                 --camera data/sensors/nav_camera.yaml [--sun-az DEG --sun-el DEG]
//                 [--seed N] [--time-s T] [--renderer egl|raycast|auto] --out DIR
//   trnsim render --scenario S.yaml --times T1,T2,... [--camera CAM.yaml]
//                 [--sun-az DEG --sun-el DEG] [--seed N] [--renderer egl|raycast|auto] --out DIR
//
// --renderer overrides the camera YAML's `renderer`. raycast renders through
// an Embree scene of the terrain (the DEM at its native posts, or the
// scenario's terrain stack as a run builds it); egl through a terrain mesh.
// A world (--terrain, or a scenario whose terrain has procedural detail)
// renders through the ray-cast camera, each frame on its own scene: the
// layers without a raster coarse, posts at half the frame's GSD under it.
//
// The pose is X_LC: position in metres (East, North, Up of L) and roll, pitch,
// yaw in degrees (render/scene_renderer.h MakeViewPoseInL: all zero looks
// straight down with image x along East). A single frame writes DIR/image.png
// (8 bits) or DIR/image.tif (12/16 bits), DIR/depth.tif and DIR/frame.json.

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "apps/cli_util.h"
#include "apps/commands.h"
#include "apps/csv_readers.h"
#include "core/config.h"
#include "core/errors.h"
#include "core/frames.h"
#include "core/log.h"
#include "core/output.h"
#include "core/rng.h"
#include "env/dem.h"
#include "env/sun.h"
#include "env/terrain_stack.h"
#include "render/embree_scene.h"
#include "sensors/camera.h"
#include "sim/frame_terrain.h"
#include "sim/run.h"
#include "sim/scenario.h"

namespace trnsim::apps {

namespace {

struct RenderArgs {
  std::string dem;
  std::string terrain;
  std::string site;
  std::string pose;
  std::string camera = "data/sensors/nav_camera.yaml";
  double sun_az_deg = 90.0;
  double sun_el_deg = 20.0;
  uint64_t seed = 1;
  double time_s = 0.0;
  std::string scenario;
  std::string times;
  std::string renderer;  ///< empty: the camera YAML's
  std::string out;
};

// The backend: --renderer when given, else the camera YAML's (auto probes EGL).
CameraBackendChoice ChooseRenderBackend(const std::string& flag, CameraConfig* cfg) {
  if (!flag.empty()) {
    cfg->backend = StringToCameraBackend(flag);
    if (cfg->backend != CameraBackend::kAuto) {
      CameraBackendChoice choice{cfg->backend,
                                 fmt::format("--renderer {} on the command line", flag)};
      spdlog::info("camera {}: renderer {} ({})", cfg->name, flag, choice.reason);
      return choice;
    }
  }
  return ChooseCameraBackend(*cfg);
}

// The view of one frame for EmbreeSceneConfig::view_crop: the field of every
// pixel (the frame's border, 4 pixels out, undistorted), 2 % wider.
SceneViewCrop CalcFrameView(const CameraConfig& cfg, const Pose& X_MC,
                            const Eigen::Vector3d& to_sun_M) {
  const CameraIntrinsics k = CalcIntrinsics(cfg);
  SceneViewCrop v;
  v.p_MC_M = X_MC.translation();
  v.R_MC = X_MC.linear();
  v.to_sun_M = cfg.shadows ? to_sun_M : Eigen::Vector3d::Zero();
  v.tan_x_min = v.tan_y_min = std::numeric_limits<double>::infinity();
  v.tan_x_max = v.tan_y_max = -std::numeric_limits<double>::infinity();
  const double u0 = -4.0, u1 = k.width + 4.0, v0 = -4.0, v1 = k.height + 4.0;
  auto add = [&](double u, double w) {
    const Eigen::Vector2d x = k.distortion.Undistort({(u - k.cx) / k.fx, (w - k.cy) / k.fy});
    v.tan_x_min = std::min(v.tan_x_min, x.x());
    v.tan_x_max = std::max(v.tan_x_max, x.x());
    v.tan_y_min = std::min(v.tan_y_min, x.y());
    v.tan_y_max = std::max(v.tan_y_max, x.y());
  };
  constexpr int kSteps = 64;
  for (int i = 0; i <= kSteps; ++i) {
    const double t = static_cast<double>(i) / kSteps;
    add(u0 + t * (u1 - u0), v0);
    add(u0 + t * (u1 - u0), v1);
    add(u0, v0 + t * (v1 - v0));
    add(u1, v0 + t * (v1 - v0));
  }
  const double wx = 0.02 * (v.tan_x_max - v.tan_x_min), wy = 0.02 * (v.tan_y_max - v.tan_y_min);
  v.tan_x_min -= wx;
  v.tan_x_max += wx;
  v.tan_y_min -= wy;
  v.tan_y_max += wy;
  return v;
}

// The renderer of `choice`; `scene` receives the Embree scene of `terrain`
// (built here, it must outlive the renderer) for the raycast backend, cut to
// `view` when given (one frame). A renderer ConfigError is re-thrown at the
// camera file's key and line.
std::unique_ptr<SceneRenderer> MakeRenderer(const CameraConfig& cfg,
                                            const CameraBackendChoice& choice,
                                            const ConfigNode& camera_node,
                                            const TerrainSource& terrain, const LandingFrame& L,
                                            std::unique_ptr<EmbreeScene>* scene,
                                            const std::optional<SceneViewCrop>& view = {}) {
  if (choice.backend == CameraBackend::kRayCast) {
    EmbreeSceneConfig sc;
    sc.view_crop = view;
    *scene = std::make_unique<EmbreeScene>(terrain, PlanSceneLayers(terrain, L, {}),
                                           sc);  // logs itself
  }
  try {
    return MakeCameraRenderer(cfg, choice, terrain, L, nullptr, scene->get());
  } catch (const ConfigError& e) {
    if (!e.file().empty()) throw;
    camera_node.Fail(e.key(), e.message());  // the camera file's key and line
  }
}

void CheckSunElevation(double sun_el_deg) {
  if (!(sun_el_deg >= -90 && sun_el_deg <= 90)) {
    throw ConfigError("--sun-el", 0, "sun-el", "must be in [-90, 90] deg");
  }
}

void RenderSingle(const RenderArgs& a) {
  if (a.pose.empty()) {
    throw UsageError("--pose \"x y z roll pitch yaw\" is required with --dem or --terrain");
  }
  if (a.out.empty()) throw UsageError("--out DIR is required");
  const Pose X_LC = ParseViewPose(a.pose);
  const ConfigNode camera_node = ConfigNode::LoadFile(ResolveShippedData(a.camera));
  CameraConfig cfg = LoadCameraConfig(camera_node);
  std::unique_ptr<TerrainSource> terrain;
  std::string terrain_path = a.dem;
  std::string site = a.site;
  const bool world = !a.terrain.empty();
  if (world) {
    terrain_path = a.terrain;
    terrain = OpenWorld(a.terrain, &site);
  } else {
    terrain = LoadDem(a.dem);
  }
  const LandingFrame L = ResolveSite(*terrain, terrain_path, site);
  const double lat = L.lat_rad(), lon = L.lon_rad();
  const Pose X_MC = L.X_ML() * X_LC;
  // Bad poses before the (costly) mesh build.
  const double h = terrain->CalcHeightAboveTerrain(X_MC.translation());
  if (!std::isfinite(h)) {
    throw ConfigError("--pose", 0, "pose", "the camera is outside the terrain's coverage");
  }
  if (h <= 0.0) {
    throw ConfigError("--pose", 0, "pose",
                      fmt::format("the camera is {:.2f} m below the terrain", -h));
  }
  CheckSunElevation(a.sun_el_deg);
  const Eigen::Vector3d to_sun_M =
      CalcSunDirectionFromAzEl(L, a.sun_az_deg * kDegToRad, a.sun_el_deg * kDegToRad);

  spdlog::info(
      "render: {} ({:.3g} m posts), site ({:.5f}, {:.5f}) deg, camera {:.1f} m above "
      "the terrain",
      terrain->description(), terrain->resolution_m(), lat * kRadToDeg, lon * kRadToDeg, h);
  std::string renderer = a.renderer;
  if (world && renderer.empty()) renderer = "raycast";
  CameraBackendChoice choice = ChooseRenderBackend(renderer, &cfg);
  if (world && a.renderer.empty()) {
    choice.reason = "a world (--terrain) renders through the ray-cast camera";
  }
  std::unique_ptr<EmbreeScene> scene;
  AlbedoMap albedo;  // a world's procedural albedo under the frame
  std::unique_ptr<SceneRenderer> backend;
  if (world) {
    // A world is drawn at the frame's resolution: its layers without a raster
    // coarse (a million posts each), and a local layer under the footprint.
    if (choice.backend != CameraBackend::kRayCast) {
      throw UsageError("--terrain renders through the ray-cast camera (--renderer raycast)");
    }
    scene = std::make_unique<EmbreeScene>(
        *terrain, PlanFrameScene(*terrain, L, X_LC.translation(), h, 0.5 * cfg.fov_rad, cfg.width));
    const Geodetic g =
        L.GeodeticOfL(Eigen::Vector3d(X_LC.translation().x(), X_LC.translation().y(), 0.0));
    const double half = 1.3 * h * std::tan(0.5 * cfg.fov_rad);
    const double gsd = h * 2.0 * std::tan(0.5 * cfg.fov_rad) / cfg.width;
    const bool has_albedo = FillWorldAlbedo(*terrain, L, g.lat_rad, g.lon_rad, half, 0.5 * gsd,
                                            cfg.photometry.albedo, &albedo);
    backend =
        MakeCameraRenderer(cfg, choice, *terrain, L, has_albedo ? &albedo : nullptr, scene.get());
  } else {
    // One pose: the scene holds what the frame sees and what shadows it.
    backend = MakeRenderer(cfg, choice, camera_node, *terrain, L, &scene,
                           CalcFrameView(cfg, X_MC, to_sun_M));
  }
  const Camera camera(cfg, std::move(backend), *terrain, L, choice);
  Rng rng = RngStreams(a.seed, 0).Stream(cfg.name);
  const CameraFrame f = camera.CalcFrame(X_MC, to_sun_M, SimTime::FromSeconds(a.time_s), &rng);
  if (!f.valid) {
    throw DataError(a.out, "no frame written: " + f.flag);
  }
  const CameraFramePaths paths = SingleFramePaths(a.out, f.bits);
  WriteCameraFrame(camera, f, paths);
  std::printf("%s\n%s\n%s\n", paths.image.c_str(), paths.depth.c_str(), paths.sidecar.c_str());
  spdlog::info("render: {} of {} pixels see terrain, {} lit; {}", f.valid_pixels,
               f.intrinsics.width * f.intrinsics.height, f.lit_pixels, f.renderer);
}

void RenderAlongScenario(const RenderArgs& args) {
  const std::string& scenario_path = args.scenario;
  const std::string camera_path = ResolveShippedData(args.camera);
  const std::string& out = args.out;
  if (args.times.empty()) throw UsageError("--times T1,T2,... is required with --scenario");
  const std::vector<double> times = ParseNumbers(args.times, "--times", 0);
  CheckSunElevation(args.sun_el_deg);
  const ScenarioConfig scenario = LoadScenarioFile(scenario_path);
  const ConfigNode camera_node = ConfigNode::LoadFile(camera_path);
  CameraConfig cfg = LoadCameraConfig(camera_node);
  const std::filesystem::path dir(out);
  // The trajectory: fly the scenario (its run folder goes to DIR/run).
  spdlog::info("render: flying {} for its trajectory (into {})", scenario_path,
               (dir / "run").string());
  RunScenario(scenario, dir / "run");
  const std::vector<TrajectoryRow> traj = ParseTrajectoryCsv(
      ReadTextFile(dir / "run" / "trajectory.csv"), dir / "run" / "trajectory.csv");
  const std::unique_ptr<TerrainStack> terrain = MakeTerrainStack(scenario.terrain);
  const LandingFrame L(scenario.site_lat_rad, scenario.site_lon_rad);
  // A world (procedural detail) is drawn as `--terrain` draws it: each frame
  // through the ray-cast camera on its own scene at its resolution.
  const bool world = terrain->has_levels_of_detail();
  std::string renderer = args.renderer;
  if (world && renderer.empty()) renderer = "raycast";
  CameraBackendChoice choice = ChooseRenderBackend(renderer, &cfg);
  if (world && args.renderer.empty()) {
    choice.reason = "the terrain has procedural detail: frames on rings at half their GSD";
  }
  if (world && choice.backend != CameraBackend::kRayCast) {
    throw UsageError(
        "the scenario's terrain has procedural detail: it renders through the ray-cast camera "
        "(--renderer raycast)");
  }
  std::unique_ptr<EmbreeScene> scene;
  std::unique_ptr<Camera> whole_scene_camera;
  // Over a world: the stack at coarse posts as the frames' outer shell, and
  // rings at half each frame's GSD under its footprint, as a run's camera
  // casts them (sim/frame_terrain.h).
  FrameTerrain frame_terrain;
  ModelContext ctx;
  AlbedoMap albedo;
  if (world) {
    scene =
        std::make_unique<EmbreeScene>(*terrain, PlanSceneLayers(*terrain, L, {}, 0.25, 1'000'000));
    ctx.terrain = terrain.get();
    ctx.ray_caster = scene.get();
    ctx.frame_scene = scene.get();
    ctx.landing_frame = &L;
  } else {
    whole_scene_camera = std::make_unique<Camera>(
        cfg, MakeRenderer(cfg, choice, camera_node, *terrain, L, &scene), *terrain, L, choice);
  }
  const RngStreams streams(args.seed, scenario.run_index);
  // The sun of --sun-az/--sun-el, fixed in L for every frame (written to each frame.json).
  const Eigen::Vector3d to_sun_M =
      CalcSunDirectionFromAzEl(L, args.sun_az_deg * kDegToRad, args.sun_el_deg * kDegToRad);
  int written = 0;
  for (size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    if (t < traj.front().t_s || t > traj.back().t_s) {
      throw UsageError(fmt::format("--times: {} s is outside the trajectory [{}, {}] s", t,
                                   traj.front().t_s, traj.back().t_s));
    }
    size_t j = 1;
    while (j + 1 < traj.size() && traj[j].t_s < t) ++j;
    const double a = (t - traj[j - 1].t_s) / std::max(traj[j].t_s - traj[j - 1].t_s, 1e-9);
    const Eigen::Vector3d p_L = (1 - a) * traj[j - 1].p_L + a * traj[j].p_L;
    // Nadir view at the vehicle, turned by the camera's mounting angles.
    const Eigen::Vector3d& rpy = cfg.mounting.rpy_rad;
    const Pose X_MC = L.X_ML() * MakeViewPoseInL(p_L, rpy[0], rpy[1], rpy[2]);
    Rng rng = streams.Stream(fmt::format("{}_{}", cfg.name, k));
    // Over a world: this frame's rings and the world's albedo under them.
    std::unique_ptr<Camera> frame_camera;
    if (world) {
      const RayCaster& caster = frame_terrain.PrepareCamera(ctx, X_MC, cfg);
      const bool has_albedo =
          frame_terrain.UpdateAlbedo(*terrain, L, cfg.photometry.albedo, &albedo);
      frame_camera = std::make_unique<Camera>(
          cfg,
          MakeCameraRenderer(cfg, choice, *terrain, L, has_albedo ? &albedo : nullptr, &caster),
          *terrain, L, choice);
    }
    const Camera& camera = world ? *frame_camera : *whole_scene_camera;
    const CameraFrame f = camera.CalcFrame(X_MC, to_sun_M, SimTime::FromSeconds(t), &rng);
    const CameraFramePaths paths = SequenceFramePaths(dir, cfg.name, static_cast<int>(k), f.bits);
    if (f.valid) {
      WriteCameraFrame(camera, f, paths);
      ++written;
    } else {
      WriteFileAtomically(paths.sidecar, camera.CalcSidecarJson(f));  // the flag, no image
      spdlog::warn("render: frame {} at t = {} s not written: {}", k, t, f.flag);
    }
    // Progress bar on stderr.
    const int width = 30, done = static_cast<int>(width * (k + 1) / times.size());
    std::fprintf(stderr, "\r[%s%s] %zu/%zu frames", std::string(done, '#').c_str(),
                 std::string(width - done, '.').c_str(), k + 1, times.size());
    std::fflush(stderr);
  }
  std::fprintf(stderr, "\n");
  spdlog::info("render: {} of {} frames written to {}", written, times.size(), out);
}

}  // namespace

void AddRenderCommand(CliCommand& app) {
  auto args = std::make_shared<RenderArgs>();
  CliCommand* cmd = app.add_subcommand(
      "render", "Render camera frames (EGL or ray cast) of a DEM from a pose, or along a scenario");
  cmd->add_option("--dem", args->dem, "DEM (GeoTIFF, PDS, ISIS3) to render")->check_existing_file();
  cmd->add_option("--terrain", args->terrain,
                  "World to render (a `terrain:` stack YAML, e.g. data/terrain/world_nominal.yaml; "
                  "ray cast, detail drawn at the frame's resolution)")
      ->check_existing_file();
  cmd->add_option("--site", args->site, "Landing-frame origin LAT,LON [deg] (default: DEM centre)");
  cmd->add_option(
      "--pose", args->pose,
      "Camera pose X_LC \"x y z roll pitch yaw\" (m ENU, deg; zeros look straight down, "
      "image x East)");
  cmd->add_option("--camera", args->camera, "Camera YAML")->capture_default_str();
  cmd->add_option("--sun-az", args->sun_az_deg, "Sun azimuth [deg from North toward East]")
      ->capture_default_str();
  cmd->add_option("--sun-el", args->sun_el_deg, "Sun elevation [deg]")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Noise seed")->capture_default_str();
  cmd->add_option("--time-s", args->time_s, "Time stamp of the frame [s]")->capture_default_str();
  cmd->add_option("--scenario", args->scenario, "Scenario YAML (batch along its trajectory)")
      ->check_existing_file();
  cmd->add_option("--times", args->times, "Frame times [s since the epoch], comma separated");
  cmd->add_option("--renderer", args->renderer,
                  "Camera backend: egl, raycast or auto (default: the camera YAML's renderer)")
      ->check_member({"egl", "raycast", "auto"});
  cmd->add_option("--out", args->out, "Output folder")->required();
  cmd->callback([args] {
    if (!args->scenario.empty()) {
      if (!args->dem.empty() || !args->terrain.empty()) {
        throw UsageError("give one of --dem, --terrain or --scenario");
      }
      RenderAlongScenario(*args);
      return;
    }
    if (!args->dem.empty() && !args->terrain.empty()) {
      throw UsageError("give either --dem or --terrain, not both");
    }
    if (args->dem.empty() && args->terrain.empty()) {
      throw UsageError("give --dem DEM or --terrain WORLD (single frame) or --scenario S --times");
    }
    RenderSingle(*args);
  });
}

}  // namespace trnsim::apps
