#include "sim/camera_model.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "core/errors.h"
#include "core/output.h"
#include "env/sun.h"
#include "sensors/camera.h"
#include "sim/frame_terrain.h"

namespace trnsim {

namespace {

class CameraModel final : public ScheduledModel {
 public:
  CameraModel(std::string name, CameraConfig config, std::set<FlightPhase> phases,
              double max_height_m, double sun_az_rad, double sun_el_rad,
              std::filesystem::path out_dir, Rng rng)
      : name_(std::move(name)),
        config_(std::move(config)),
        phases_(std::move(phases)),
        max_height_m_(max_height_m),
        sun_az_rad_(sun_az_rad),
        sun_el_rad_(sun_el_rad),
        rng_(rng),
        period_(SimTime::PeriodOfRate(config_.rate_hz)),
        out_dir_(std::move(out_dir)) {}

  std::string name() const override { return name_; }
  SimTime period() const override { return period_; }
  bool RunsInPhase(FlightPhase phase) const override { return phases_.count(phase) > 0; }
  /// The Sun direction in M for every frame (instead of azimuth/elevation).
  void set_sun_M(const Eigen::Vector3d& u_M) { sun_M_ = u_M.normalized(); }

  std::vector<Measurement> Update(SimTime t, const KinematicState& truth,
                                  const TruthExtras& /*extras*/, const ModelContext& ctx) override {
    if (ctx.terrain == nullptr || ctx.landing_frame == nullptr) return {};
    const double h = ctx.terrain->CalcHeightAboveTerrain(truth.p_MB_M);
    if (!(h <= max_height_m_)) return {};
    const Ellipsoid& e = ctx.landing_frame->ellipsoid();
    const Geodetic g = e.CalcGeodetic(truth.p_MB_M);
    // Nadir view in the local ENU frame at the vehicle.
    const LandingFrame local(g.lat_rad, g.lon_rad, e);
    const Eigen::Vector3d p_local = local.ToL(truth.p_MB_M);
    const Eigen::Vector3d& rpy = config_.mounting.rpy_rad;
    const Pose X_MC = local.X_ML() * MakeViewPoseInL(p_local, rpy[0], rpy[1], rpy[2]);
    if (!choice_) choice_ = ChooseCameraBackend(config_);
    const RayCaster* caster = ctx.ray_caster;
    if (choice_->backend == CameraBackend::kRayCast && caster != nullptr) {
      // Over a world: rings of posts at half this frame's GSD under its
      // footprint (sim/frame_terrain.h).
      caster = &frame_terrain_.PrepareCamera(ctx, X_MC, config_);
    }
    EnsureCamera(*ctx.terrain, caster, g, std::max(h, 1.0), ctx.frame_scene != nullptr);
    if (ctx.frame_scene != nullptr && choice_->backend == CameraBackend::kRayCast) {
      // The world's albedo under this frame's rings (sim/frame_terrain.h).
      frame_terrain_.UpdateAlbedo(*ctx.terrain, *mesh_frame_, config_.photometry.albedo,
                                  &albedo_map_);
    }
    const Eigen::Vector3d to_sun_M =
        sun_M_ ? *sun_M_ : CalcSunDirectionFromAzEl(*ctx.landing_frame, sun_az_rad_, sun_el_rad_);
    if (sun_M_ && frames_taken_ == 0) {
      const SunAzEl ae = CalcSunAzEl(*ctx.landing_frame, *sun_M_);
      spdlog::info(
          "{}: the Sun from the ephemeris at azimuth {:.2f} deg, elevation {:.2f} deg "
          "at the site",
          name_, ae.azimuth_rad * kRadToDeg, ae.elevation_rad * kRadToDeg);
    }
    const CameraFrame f = camera_->CalcFrame(X_MC, to_sun_M, t, &rng_);
    const int k = static_cast<int>(frames_taken_++);
    if (!f.valid) {
      spdlog::debug("{}: frame at t = {:.3f} s flagged: {}", name_, t.seconds(), f.flag);
    }
    // Streamed: the frame is written now (each file atomically) and released.
    std::string image;
    if (!out_dir_.empty()) {
      const CameraFramePaths paths = SequenceFramePaths(out_dir_ / "images", name_, k, f.bits);
      if (f.valid) {
        WriteCameraFrame(*camera_, f, paths);
        image = paths.image.filename().string();
      } else {
        WriteFileAtomically(paths.sidecar, camera_->CalcSidecarJson(f));  // no image
      }
      if (!index_) {
        index_ = std::make_unique<AtomicOutputFile>(out_dir_ / "sensors" / (name_ + ".csv"));
        index_->stream() << "t_s,valid,flag,valid_pixels,lit_pixels,image\n";
      }
      index_->stream() << fmt::format("{:.6f},{},\"{}\",{},{},{}\n", f.t.seconds(), f.valid ? 1 : 0,
                                      f.flag, f.valid_pixels, f.lit_pixels, image);
    }
    FrameMeasurement m;
    m.sensor = name_;
    m.t = t;
    m.valid = f.valid;
    m.product = image.empty() ? std::string() : (std::filesystem::path("images") / image).string();
    m.valid_pixels = f.valid_pixels;
    m.R_MS = X_MC.linear();
    m.p_BS_B = config_.mounting.p_BC_B;
    return {m};
  }

  void Finish() override {
    if (index_) index_->Commit();
  }

  long samples() const override { return frames_taken_; }
  bool draws_frames() const override { return true; }

 private:
  void EnsureCamera(const TerrainSource& terrain, const RayCaster* caster, const Geodetic& g,
                    double h, bool world) {
    if (choice_->backend == CameraBackend::kRayCast) {
      // The caster (the run's Embree scene, or this camera's frame scene over
      // it) covers the whole terrain: one renderer for the whole run.
      if (camera_ != nullptr) return;
      mesh_frame_ = std::make_unique<LandingFrame>(g.lat_rad, g.lon_rad);
      camera_ =
          std::make_unique<Camera>(config_,
                                   MakeCameraRenderer(config_, *choice_, terrain, *mesh_frame_,
                                                      world ? &albedo_map_ : nullptr, caster),
                                   terrain, *mesh_frame_, *choice_);
      return;
    }
    const double ifov = 2.0 * std::tan(0.5 * config_.fov_rad) / config_.width;
    const double native =
        config_.mesh.finest_spacing_m > 0 ? config_.mesh.finest_spacing_m : terrain.resolution_m();
    const double spacing = std::max(native, 0.5 * h * ifov);
    // Over a world the mesh spans a few footprints, not the whole site: its
    // finest posts follow the GSD (0.1 m over 10 km would not fit).
    const double half_width =
        world ? std::min(config_.mesh.half_width_m,
                         std::max(3.0 * h * std::tan(0.5 * config_.fov_rad), 128.0 * spacing))
              : config_.mesh.half_width_m;
    if (camera_ != nullptr) {
      const Eigen::Vector3d p =
          mesh_frame_->ToL(mesh_frame_->ellipsoid().CalcCartesian({g.lat_rad, g.lon_rad, 0.0}));
      const bool moved = std::max(std::abs(p.x()), std::abs(p.y())) > 0.5 * mesh_half_width_m_;
      const bool rescaled = h > 2.0 * mesh_height_m_ || h < 0.5 * mesh_height_m_;
      if (!moved && !(rescaled && spacing != mesh_spacing_m_)) return;
    }
    mesh_frame_ = std::make_unique<LandingFrame>(g.lat_rad, g.lon_rad);
    CameraConfig c = config_;
    c.mesh.finest_spacing_m = spacing;
    c.mesh.half_width_m = half_width;
    const bool albedo =
        world && FillWorldAlbedo(terrain, *mesh_frame_, g.lat_rad, g.lon_rad, half_width, spacing,
                                 config_.photometry.albedo, &albedo_map_);
    // A new renderer and camera (the frames taken are already written).
    camera_ = std::make_unique<Camera>(c,
                                       MakeCameraRenderer(c, *choice_, terrain, *mesh_frame_,
                                                          albedo ? &albedo_map_ : nullptr, nullptr),
                                       terrain, *mesh_frame_, *choice_);
    mesh_height_m_ = h;
    mesh_spacing_m_ = spacing;
    mesh_half_width_m_ = half_width;
    ++mesh_builds_;
    spdlog::debug("{}: terrain mesh {} at ({:.4f}, {:.4f}) deg, {:.2f} m posts", name_,
                  mesh_builds_, g.lat_rad * kRadToDeg, g.lon_rad * kRadToDeg, spacing);
  }

  std::string name_;
  CameraConfig config_;
  std::set<FlightPhase> phases_;
  double max_height_m_;
  double sun_az_rad_;
  double sun_el_rad_;
  std::optional<Eigen::Vector3d> sun_M_;
  Rng rng_;
  SimTime period_;
  std::optional<CameraBackendChoice> choice_;
  std::unique_ptr<LandingFrame> mesh_frame_;
  std::unique_ptr<Camera> camera_;
  double mesh_height_m_ = 0.0;
  double mesh_spacing_m_ = 0.0;
  double mesh_half_width_m_ = 0.0;
  FrameTerrain frame_terrain_;
  AlbedoMap albedo_map_;  // over a world: its albedo where the frames look
  int mesh_builds_ = 0;
  long frames_taken_ = 0;
  std::filesystem::path out_dir_;
  std::unique_ptr<AtomicOutputFile> index_;
};

}  // namespace

void RegisterCameraModel(ScheduledModelRegistry* registry) {
  registry->Register(
      "camera",
      [](const std::string& name, const ConfigNode& cfg,
         const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
        cfg.MarkUsed("type");
        cfg.Require("camera");
        CameraConfig camera;
        if (cfg.HasMap("camera")) {  // inline (Monte Carlo dispersions)
          camera = LoadCameraConfig(cfg.Child("camera"));
        } else {
          std::filesystem::path camera_path;
          cfg.ReadPath("camera", &camera_path);
          camera = LoadCameraConfigFile(camera_path);
        }
        ReadModelRate(cfg, &camera.rate_hz);
        std::set<FlightPhase> phases = ReadModelPhases(cfg, {"braking", "approach"});
        double max_height_m = 8000.0, az = 90.0 * kDegToRad, el = 20.0 * kDegToRad;
        cfg.Read("max_height_m", &max_height_m);
        cfg.CheckPositive("max_height_m", max_height_m);
        std::optional<Eigen::Vector3d> sun_M;
        if (cfg.Has("sun_utc")) {
          // The Sun from the ephemeris (env/sun.h) at that
          // instant, held for the run.
          if (cfg.Has("sun_azimuth_deg") || cfg.Has("sun_elevation_deg")) {
            cfg.Fail("sun_utc", "give sun_utc or sun_azimuth_deg/sun_elevation_deg, not both");
          }
          std::string utc;
          cfg.Read("sun_utc", &utc);
          sun_M = CalcSunDirectionM(ParseUtc(utc, "sun_utc"));
        }
        cfg.ReadDegrees("sun_azimuth_deg", &az);
        cfg.ReadDegrees("sun_elevation_deg", &el);
        cfg.CheckRange("sun_elevation_deg", el * kRadToDeg, -90.0, 90.0);
        cfg.Finish();
        auto model =
            std::make_unique<CameraModel>(name, std::move(camera), std::move(phases), max_height_m,
                                          az, el, ctx.out_dir, ctx.streams->Stream(name));
        if (sun_M) model->set_sun_M(*sun_M);
        return model;
      });
}

}  // namespace trnsim
