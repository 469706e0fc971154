#include "sim/trn_model.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>
#include <vector>

#include "core/errors.h"
#include "core/output.h"
#include "env/sun.h"
#include "sensors/camera.h"
#include "sim/frame_terrain.h"
#include "trn/map_database.h"
#include "trn/position_fix.h"

namespace trnsim {

namespace {

struct TrnMapSpec {
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();  ///< east, north in L
  Eigen::Vector2d size_m = Eigen::Vector2d(10000, 10000);
  double gsd_m = 12.0;
};

/// Where the registration's prior pose comes from.
enum class TrnPrior {
  kNavigation,  ///< the flight software's navigation estimate and its covariance
  kTruthError,  ///< the true pose plus a drawn error of prior_sigma_m
};

constexpr std::string_view TrnPriorToString(TrnPrior p) {
  return p == TrnPrior::kNavigation ? "navigation" : "truth_error";
}

struct TrnModelConfig {
  CameraConfig camera;
  std::set<FlightPhase> phases;
  double max_height_m = 8000.0;
  double min_height_m = 500.0;
  double sun_az_rad = 90.0 * kDegToRad;
  double sun_el_rad = 20.0 * kDegToRad;
  Eigen::Vector2d map_sun_offset_rad = Eigen::Vector2d::Zero();
  trn::RegistrationMethod method = trn::RegistrationMethod::kAuto;
  TrnPrior prior = TrnPrior::kNavigation;
  double prior_sigma_m = 100.0;  ///< truth_error: the drawn error's horizontal 1-sigma
  /// navigation: the clamp on the 1-sigma taken from the estimate's covariance.
  double prior_sigma_min_m = 100.0;
  double prior_sigma_max_m = 1000.0;
  bool reject_outside_prior = false;  ///< prior_check: reject
  std::vector<TrnMapSpec> maps;
  std::filesystem::path map_cache;
};

struct LoadedMap {
  std::unique_ptr<trn::MapDatabase> map;
  std::unique_ptr<trn::PositionFixer> fixer;
};

class TrnModel final : public ScheduledModel {
 public:
  TrnModel(std::string name, TrnModelConfig config, std::filesystem::path out_dir, Rng rng)
      : name_(std::move(name)),
        cfg_(std::move(config)),
        rng_(rng),
        period_(SimTime::PeriodOfRate(cfg_.camera.rate_hz)),
        out_dir_(std::move(out_dir)) {}

  std::string name() const override { return name_; }
  SimTime period() const override { return period_; }
  bool RunsInPhase(FlightPhase phase) const override { return cfg_.phases.count(phase) > 0; }

  std::vector<Measurement> Update(SimTime t, const KinematicState& truth,
                                  const TruthExtras& /*extras*/, const ModelContext& ctx) override {
    if (ctx.terrain == nullptr || ctx.landing_frame == nullptr || ctx.ray_caster == nullptr) {
      return {};
    }
    const double h = ctx.terrain->CalcHeightAboveTerrain(truth.p_MB_M);
    if (!(h <= cfg_.max_height_m && h >= cfg_.min_height_m)) return {};
    const LandingFrame& L = *ctx.landing_frame;
    EnsureMaps(*ctx.terrain, L);
    const Ellipsoid& e = L.ellipsoid();
    const Geodetic g = e.CalcGeodetic(truth.p_MB_M);
    // Truth side: the frame (nadir view, as the camera model).
    const LandingFrame local(g.lat_rad, g.lon_rad, e);
    const Eigen::Vector3d& rpy = cfg_.camera.mounting.rpy_rad;
    const Pose X_MC =
        local.X_ML() * MakeViewPoseInL(local.ToL(truth.p_MB_M), rpy[0], rpy[1], rpy[2]);
    // Over a world: rings at half this frame's GSD (sim/frame_terrain.h).
    const RayCaster& caster = frame_terrain_.PrepareCamera(ctx, X_MC, cfg_.camera);
    if (camera_ == nullptr) {
      frame_ = std::make_unique<LandingFrame>(g.lat_rad, g.lon_rad);
      const CameraBackendChoice choice{CameraBackend::kRayCast,
                                       "trn model: ray cast on the run's scene"};
      camera_ = std::make_unique<Camera>(
          cfg_.camera,
          MakeCameraRenderer(cfg_.camera, choice, *ctx.terrain, *frame_,
                             ctx.frame_scene != nullptr ? &albedo_map_ : nullptr, &caster),
          *ctx.terrain, *frame_, choice);
    }
    if (ctx.frame_scene != nullptr) {  // the world's albedo under the frame's rings
      frame_terrain_.UpdateAlbedo(*ctx.terrain, *frame_, cfg_.camera.photometry.albedo,
                                  &albedo_map_);
    }
    const Eigen::Vector3d to_sun_M = CalcSunDirectionFromAzEl(L, cfg_.sun_az_rad, cfg_.sun_el_rad);
    const CameraFrame f = camera_->CalcFrame(X_MC, to_sun_M, t, &rng_);
    // The prior pose (the attitude is known onboard: the true one).
    Pose X_MC_prior = X_MC;
    double prior_sigma_m = cfg_.prior_sigma_m;
    bool have_prior = true;
    if (cfg_.prior == TrnPrior::kTruthError) {
      // Truth moved by the modelled navigation error.
      const Eigen::Vector3d err_L(rng_.Normal(0.0, cfg_.prior_sigma_m),
                                  rng_.Normal(0.0, cfg_.prior_sigma_m),
                                  rng_.Normal(0.0, 0.25 * cfg_.prior_sigma_m));
      X_MC_prior.translation() += L.R_ML() * err_L;
    } else if (ctx.estimate != nullptr && ctx.estimate->valid) {
      // The navigation estimate propagated with its velocity to the frame
      // time, plus the camera's offset from the vehicle origin; the sigma is
      // the larger axis of its horizontal position covariance (local ENU).
      const NavEstimate& est = *ctx.estimate;
      const Eigen::Vector3d p_MB_est = est.p_MB_M + est.v_MB_M * (t.seconds() - est.t_s);
      X_MC_prior.translation() = p_MB_est + (X_MC.translation() - truth.p_MB_M);
      const Eigen::Matrix3d R_ML = local.R_ML();
      const Eigen::Matrix2d cov_h =
          (R_ML.transpose() * est.covariance.topLeftCorner<3, 3>() * R_ML).topLeftCorner<2, 2>();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(0.5 * (cov_h + cov_h.transpose()));
      const double s = std::sqrt(std::max(eig.eigenvalues().maxCoeff(), 0.0));
      prior_sigma_m = std::clamp(std::isfinite(s) ? s : cfg_.prior_sigma_max_m,
                                 cfg_.prior_sigma_min_m, cfg_.prior_sigma_max_m);
    } else {
      have_prior = false;
    }

    TrnFixMeasurement m;
    m.sensor = name_;
    m.t = t;
    m.R_MS = X_MC.linear();
    m.p_BS_B = cfg_.camera.mounting.p_BC_B;
    m.method = trn::RegistrationMethodToString(cfg_.method);
    trn::PositionFix fix;
    if (!f.valid) {
      m.reason = "no frame: " + f.flag;
    } else if (!have_prior) {
      m.reason = "no navigation estimate for the prior";
    } else {
      trn::PositionFixer* fixer = ChooseFixer(X_MC, h);
      if (fixer == nullptr) {
        m.reason = "no map covers the view";
      } else {
        trn::GrayImage img;
        img.width = f.dn.width;
        img.height = f.dn.height;
        img.pixels.assign(f.dn.pixels.begin(), f.dn.pixels.end());
        fixer->set_prior_sigma_m(prior_sigma_m);
        fix = fixer->CalcFix(img, ToPinhole(f.intrinsics), X_MC_prior);
        spdlog::debug("{}: t = {:.1f} s prior ({}) {:.1f} m off truth, sigma {:.1f} m", name_,
                      t.seconds(), TrnPriorToString(cfg_.prior),
                      (X_MC_prior.translation() - X_MC.translation()).norm(), prior_sigma_m);
        m.method = trn::RegistrationMethodToString(fix.registration.method);
        m.inliers = fix.registration.inliers;
        m.score = fix.registration.score;
        if (fix.valid) {
          m.valid = true;
          m.p_MS_M = fix.p_MC_M;
          m.cov_p_M = fix.cov_p_M;
        }
        m.reason = fix.reason;  // valid: empty, or the note that it lies outside the prior
      }
    }
    WriteRow(t, m, fix, L.ToL(X_MC.translation()), L);
    return {m};
  }

  void Finish() override {
    if (index_) index_->Commit();
  }

  long samples() const override { return frames_; }
  bool draws_frames() const override { return true; }

 private:
  static trn::PinholeCamera ToPinhole(const CameraIntrinsics& K) {
    trn::PinholeCamera c;
    c.width = K.width;
    c.height = K.height;
    c.fx = K.fx;
    c.fy = K.fy;
    c.cx = K.cx;
    c.cy = K.cy;
    c.k1 = K.distortion.k1;
    c.k2 = K.distortion.k2;
    c.k3 = K.distortion.k3;
    c.p1 = K.distortion.p1;
    c.p2 = K.distortion.p2;
    return c;
  }

  void EnsureMaps(const TerrainSource& terrain, const LandingFrame& L) {
    if (!maps_.empty()) return;
    for (size_t i = 0; i < cfg_.maps.size(); ++i) {
      const TrnMapSpec& s = cfg_.maps[i];
      trn::MapConfig mc;
      const Geodetic c = L.GeodeticOfL({s.center_m.x(), s.center_m.y(), 0.0});
      mc.center_lat_rad = c.lat_rad;
      mc.center_lon_rad = c.lon_rad;
      mc.size_east_m = s.size_m.x();
      mc.size_north_m = s.size_m.y();
      mc.gsd_m = s.gsd_m;
      mc.sun_azimuth_rad = cfg_.sun_az_rad + cfg_.map_sun_offset_rad.x();
      mc.sun_elevation_rad = cfg_.sun_el_rad + cfg_.map_sun_offset_rad.y();
      mc.photometry = cfg_.camera.photometry;
      LoadedMap lm;
      const std::filesystem::path dir =
          cfg_.map_cache.empty() ? std::filesystem::path()
                                 : cfg_.map_cache / fmt::format("{}_map{}_{}m", name_, i, s.gsd_m);
      if (!dir.empty() && PathExists(dir / "map.json")) {
        trn::MapDatabase cached = trn::ReadMapDatabase(dir);
        const trn::MapConfig& cc = cached.config();
        if (std::abs(cc.center_lat_rad - mc.center_lat_rad) < 1e-12 &&
            std::abs(cc.center_lon_rad - mc.center_lon_rad) < 1e-12 && cc.gsd_m == mc.gsd_m &&
            cc.size_east_m == mc.size_east_m && cc.size_north_m == mc.size_north_m &&
            std::abs(cc.sun_azimuth_rad - mc.sun_azimuth_rad) < 1e-9 &&
            std::abs(cc.sun_elevation_rad - mc.sun_elevation_rad) < 1e-9) {
          lm.map = std::make_unique<trn::MapDatabase>(std::move(cached));
          spdlog::info("{}: map {} ({} m/px) from the cache {}", name_, i, s.gsd_m, dir.string());
        }
      }
      if (!lm.map) {
        spdlog::info("{}: rendering map {} ({:.0f} x {:.0f} m at {} m/px)", name_, i, s.size_m.x(),
                     s.size_m.y(), s.gsd_m);
        lm.map = std::make_unique<trn::MapDatabase>(trn::RenderMapDatabase(terrain, mc));
        if (!dir.empty()) trn::WriteMapDatabase(*lm.map, dir);
      }
      trn::FixConfig fc;
      fc.registration.method = cfg_.method;
      fc.prior_sigma_m = cfg_.prior_sigma_m;
      fc.registration.reject_outside_prior = cfg_.reject_outside_prior;
      lm.fixer = std::make_unique<trn::PositionFixer>(*lm.map, fc);
      maps_.push_back(std::move(lm));
    }
  }

  // The map whose GSD is closest (in ratio) to the image's at nadir among
  // those covering the nadir point with half the footprint around it.
  trn::PositionFixer* ChooseFixer(const Pose& X_MC, double h) {
    const double gsd_img = h * 2.0 * std::tan(0.5 * cfg_.camera.fov_rad) / cfg_.camera.width;
    const double half_footprint_m = 0.5 * gsd_img * cfg_.camera.width;
    trn::PositionFixer* best = nullptr;
    double best_d = 1e300;
    for (LoadedMap& lm : maps_) {
      const Eigen::Vector2d px = lm.map->CalcPixelOfPoint(X_MC.translation());
      const double margin = 0.5 * half_footprint_m / lm.map->config().gsd_m;
      if (px.x() < margin || px.y() < margin || px.x() > lm.map->grid().cols - 1 - margin ||
          px.y() > lm.map->grid().rows - 1 - margin)
        continue;
      const double d = std::abs(std::log(gsd_img / lm.map->config().gsd_m));
      if (d < best_d) {
        best_d = d;
        best = lm.fixer.get();
      }
    }
    return best;
  }

  void WriteRow(SimTime t, const TrnFixMeasurement& m, const trn::PositionFix& fix,
                const Eigen::Vector3d& truth_L, const LandingFrame& L) {
    ++frames_;
    if (out_dir_.empty()) return;
    if (!index_) {
      index_ = std::make_unique<AtomicOutputFile>(out_dir_ / "sensors" / (name_ + ".csv"));
      index_->stream() << "t_s,status,method,fix_e_m,fix_n_m,fix_u_m,truth_e_m,truth_n_m,"
                          "truth_u_m,sigma_e_m,sigma_n_m,sigma_u_m,inliers,score,runtime_ms,"
                          "prior_offset_sigma\n";
    }
    Eigen::Vector3d p = Eigen::Vector3d::Constant(std::nan(""));
    Eigen::Vector3d s = p;
    if (m.valid) {
      p = L.ToL(m.p_MS_M);
      s = (L.R_ML().transpose() * m.cov_p_M * L.R_ML()).diagonal().cwiseSqrt();
    }
    index_->stream() << fmt::format(
        "{:.6f},{},{},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{},{:.4f},"
        "{:.1f},{:.2f}\n",
        t.seconds(),
        !m.valid            ? "failed"
        : fix.outside_prior ? "outside_prior"
                            : "ok",
        m.method, p.x(), p.y(), p.z(), truth_L.x(), truth_L.y(), truth_L.z(), s.x(), s.y(), s.z(),
        m.inliers, m.score, fix.runtime_ms, fix.prior_offset_sigma);
    if (!m.valid) spdlog::debug("{}: t = {:.1f} s failed: {}", name_, t.seconds(), m.reason);
  }

  std::string name_;
  TrnModelConfig cfg_;
  Rng rng_;
  SimTime period_;
  std::filesystem::path out_dir_;
  std::vector<LoadedMap> maps_;
  std::unique_ptr<LandingFrame> frame_;
  std::unique_ptr<Camera> camera_;
  FrameTerrain frame_terrain_;
  AlbedoMap albedo_map_;
  std::unique_ptr<AtomicOutputFile> index_;
  long frames_ = 0;
};

}  // namespace

void RegisterTrnModel(ScheduledModelRegistry* registry) {
  registry->Register(
      "trn",
      [](const std::string& name, const ConfigNode& cfg,
         const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
        cfg.MarkUsed("type");
        cfg.Require("camera");
        TrnModelConfig c;
        if (cfg.HasMap("camera")) {
          c.camera = LoadCameraConfig(cfg.Child("camera"));
        } else {
          std::filesystem::path camera_path;
          cfg.ReadPath("camera", &camera_path);
          c.camera = LoadCameraConfigFile(camera_path);
        }
        ReadModelRate(cfg, &c.camera.rate_hz);
        c.phases = ReadModelPhases(cfg, {"braking", "approach"});
        cfg.Read("max_height_m", &c.max_height_m);
        cfg.CheckPositive("max_height_m", c.max_height_m);
        cfg.Read("min_height_m", &c.min_height_m);
        cfg.CheckRange("min_height_m", c.min_height_m, 0.0, c.max_height_m);
        cfg.ReadDegrees("sun_azimuth_deg", &c.sun_az_rad);
        cfg.ReadDegrees("sun_elevation_deg", &c.sun_el_rad);
        cfg.CheckRange("sun_elevation_deg", c.sun_el_rad * kRadToDeg, 0.0, 90.0, true);
        Eigen::Vector2d off = Eigen::Vector2d::Zero();
        cfg.Read("map_sun_offset_deg", &off);
        c.map_sun_offset_rad = off * kDegToRad;
        const double map_el = (c.sun_el_rad + c.map_sun_offset_rad.y()) * kRadToDeg;
        if (!(map_el > 0 && map_el <= 90)) {
          cfg.Fail("map_sun_offset_deg", fmt::format("the maps' sun elevation {} deg is not in "
                                                     "(0, 90]",
                                                     map_el));
        }
        std::string method = "auto";
        cfg.Read("method", &method);
        try {
          c.method = trn::StringToRegistrationMethod(method);
        } catch (const ConfigError& e) {
          cfg.Fail("method", e.message());
        }
        std::string prior = "navigation";
        cfg.Read("prior", &prior);
        if (prior == "navigation") {
          c.prior = TrnPrior::kNavigation;
        } else if (prior == "truth_error") {
          c.prior = TrnPrior::kTruthError;
        } else {
          cfg.Fail("prior", fmt::format("unknown prior '{}' (navigation or truth_error)", prior));
        }
        cfg.Read("prior_sigma_m", &c.prior_sigma_m);
        cfg.CheckPositive("prior_sigma_m", c.prior_sigma_m);
        cfg.Read("prior_sigma_min_m", &c.prior_sigma_min_m);
        cfg.CheckPositive("prior_sigma_min_m", c.prior_sigma_min_m);
        cfg.Read("prior_sigma_max_m", &c.prior_sigma_max_m);
        cfg.CheckRange("prior_sigma_max_m", c.prior_sigma_max_m, c.prior_sigma_min_m, 1e6);
        std::string check = c.prior == TrnPrior::kNavigation ? "report" : "reject";
        cfg.Read("prior_check", &check);
        if (check != "report" && check != "reject") {
          cfg.Fail("prior_check",
                   fmt::format("unknown prior_check '{}' (report or reject)", check));
        }
        c.reject_outside_prior = check == "reject";
        if (cfg.Has("map_cache")) cfg.ReadPath("map_cache", &c.map_cache);
        cfg.Require("maps");
        for (const ConfigNode& m : cfg.Sequence("maps")) {
          TrnMapSpec s;
          m.Read("center_m", &s.center_m);
          m.ReadRequired("size_m", &s.size_m);
          m.ReadRequired("gsd_m", &s.gsd_m);
          m.CheckPositive("gsd_m", s.gsd_m);
          m.CheckPositive("size_m", std::min(s.size_m.x(), s.size_m.y()));
          m.Finish();
          c.maps.push_back(s);
        }
        if (c.maps.empty()) cfg.Fail("maps", "needs at least one map");
        cfg.Finish();
        return std::make_unique<TrnModel>(name, std::move(c), ctx.out_dir,
                                          ctx.streams->Stream(name));
      });
}

}  // namespace trnsim
