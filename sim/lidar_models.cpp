#include "sim/lidar_models.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <memory>
#include <set>
#include <vector>

#include "core/errors.h"
#include "core/output.h"
#include "sensors/doppler_lidar.h"
#include "sensors/flash_lidar.h"
#include "sensors/laser_altimeter.h"
#include "sensors/lidar_gimbal.h"
#include "sensors/lidar_io.h"
#include "sim/frame_terrain.h"

namespace trnsim {

namespace {

std::string Num(double v) { return std::isfinite(v) ? FormatDouble(v) : "nan"; }

// X_MS for nadir pointing: boresight along the local down at the vehicle,
// image x East, y South; the sensor at the mounting's position on B.
Pose NadirX_MS(const KinematicState& truth, const MountingConfig& mount) {
  const Ellipsoid& e = Ellipsoid::Moon();
  const Eigen::Vector3d p = truth.p_MB_M + truth.R_MB * mount.p_BS_B;
  const Geodetic g = e.CalcGeodetic(p);
  Eigen::Matrix3d R_LS;
  R_LS << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  return MakePose(e.CalcRotationEnu(g.lat_rad, g.lon_rad) * R_LS, p);
}

class FlashLidarModel final : public ScheduledModel {
 public:
  enum class Pointing { kNadir, kBody, kGimbal };
  FlashLidarModel(std::string name, FlashLidarConfig config, std::set<FlightPhase> phases,
                  double max_height_m, int max_frames, Pointing pointing, GimbalConfig gimbal,
                  std::vector<double> times_s, std::filesystem::path output_dir,
                  const std::filesystem::path& out_dir, Rng rng)
      : name_(std::move(name)),
        lidar_(config, rng),
        phases_(std::move(phases)),
        max_height_m_(max_height_m),
        max_frames_(max_frames),
        pointing_(pointing),
        gimbal_(gimbal),
        times_s_(std::move(times_s)),
        output_dir_(std::move(output_dir)),
        period_(times_s_.empty() ? SimTime::PeriodOfRate(config.rate_hz)
                                 : SimTime::FromMicroseconds(100000)),
        out_dir_(out_dir) {
    if (!out_dir_.empty()) {
      index_ = std::make_unique<AtomicOutputFile>(out_dir_ / "sensors" / (name_ + ".csv"));
      index_->stream() << "frame,t_s,valid_pixels,height_m,folder\n";
    }
  }

  std::string name() const override { return name_; }
  SimTime period() const override { return period_; }
  bool RunsInPhase(FlightPhase phase) const override {
    return !times_s_.empty() || phases_.count(phase) > 0;
  }
  bool IsActive(FlightPhase phase, const KinematicState& truth) const override {
    if (frames_ >= max_frames_) return false;
    if (!times_s_.empty())
      return next_time_ < times_s_.size() && truth.t.seconds() >= times_s_[next_time_] - 1e-9;
    return phases_.count(phase) > 0;
  }
  std::vector<Measurement> Update(SimTime t, const KinematicState& truth,
                                  const TruthExtras& /*extras*/, const ModelContext& ctx) override {
    if (ctx.ray_caster == nullptr || ctx.terrain == nullptr) return {};
    if (!times_s_.empty()) {
      if (next_time_ >= times_s_.size() || t.seconds() < times_s_[next_time_] - 1e-9) return {};
      while (next_time_ < times_s_.size() && t.seconds() >= times_s_[next_time_] - 1e-9)
        ++next_time_;
    } else {
      const double h = ctx.terrain->CalcHeightAboveTerrain(truth.p_MB_M);
      if (!(h <= max_height_m_)) return {};
    }
    KinematicState k = truth;
    k.t = t;
    const double height_m = ctx.terrain->CalcHeightAboveTerrain(truth.p_MB_M);
    FlashLidarFrame frame;
    const FlashLidarConfig& lc = lidar_.config();
    // The frame's terrain (over a world: rings at half its GSD under the
    // footprint, sim/frame_terrain.h).
    auto caster_for = [&](const Pose& X_MS) -> const RayCaster& {
      return frame_terrain_.Prepare(ctx, X_MS.linear(), X_MS.translation(), lc.fov_x_rad,
                                    lc.fov_y_rad, lc.cols, lc.rows);
    };
    if (pointing_ == Pointing::kNadir) {
      const Pose X_MS = NadirX_MS(k, lc.mounting);
      frame = lidar_.CalcFrameAt(X_MS, t, caster_for(X_MS));
    } else if (pointing_ == Pointing::kGimbal) {
      if (ctx.landing_frame == nullptr) return {};
      // The gimbal aims at the next point of its scan on the terrain (its
      // pointing error is not modelled).
      const LandingFrame& L = *ctx.landing_frame;
      const Eigen::Vector2d aim = CalcGimbalAim(gimbal_, frames_);
      Eigen::Vector3d aim_L(aim.x(), aim.y(), 0.0);
      const double h = ctx.terrain->CalcHeightBelow(L, aim_L);
      aim_L.z() = std::isfinite(h) ? h : 0.0;
      const Eigen::Vector3d p_MS_M = k.p_MB_M + k.R_MB * lc.mounting.p_BS_B;
      const Pose X_MS = CalcAimedX_MS(p_MS_M, L.ToM(aim_L), L);
      frame = lidar_.CalcFrameAt(X_MS, t, caster_for(X_MS));
    } else {
      BodyMotion m;
      m.truth = k;
      const Pose X_MS = MakePose(k.R_MB, k.p_MB_M) * lc.mounting.X_BS();
      frame = lidar_.CalcFrame(m, caster_for(X_MS));
    }
    const int index = frames_++;
    spdlog::debug("{}: frame {} at t = {:.3f} s, {} returns", name_, index, t.seconds(),
                  frame.valid_count());
    // Streamed: the frame is written now and its pixels released.
    const std::string folder = fmt::format("frame_{:04d}", index);
    if (index_) {
      WriteFlashLidarFrame(out_dir_ / output_dir_ / folder, frame, lidar_);
      index_->stream() << fmt::format("{},{},{},{},{}\n", index, Num(frame.t.seconds()),
                                      frame.valid_count(), Num(height_m),
                                      (output_dir_ / folder).string());
    }
    FrameMeasurement m;
    m.sensor = name_;
    m.t = t;
    m.valid = frame.valid_count() > 0;
    m.product = (output_dir_ / folder).string();
    m.valid_pixels = frame.valid_count();
    m.R_MS = frame.X_MS.linear();
    m.p_BS_B = lidar_.config().mounting.p_BS_B;
    m.p_BS_M = k.R_MB * m.p_BS_B;
    return {m};
  }
  void Finish() override {
    if (!index_) return;
    index_->Commit();
    spdlog::info("{}: {} flash-LIDAR frames in {}", name_, frames_,
                 (out_dir_ / output_dir_).string());
  }
  long samples() const override { return frames_; }
  bool draws_frames() const override { return true; }

 private:
  std::string name_;
  FlashLidar lidar_;
  FrameTerrain frame_terrain_;
  std::set<FlightPhase> phases_;
  double max_height_m_;
  int max_frames_;
  Pointing pointing_;
  GimbalConfig gimbal_;
  std::vector<double> times_s_;
  size_t next_time_ = 0;
  std::filesystem::path output_dir_;
  SimTime period_;
  std::filesystem::path out_dir_;
  std::unique_ptr<AtomicOutputFile> index_;
  int frames_ = 0;
};

// Name, period and phase set of a model that runs at a fixed rate in the
// phases its scenario block lists, and its log sensors/<name>.csv, streamed
// row by row and committed at the end.
class PhasedModel : public ScheduledModel {
 public:
  PhasedModel(std::string name, double rate_hz, std::set<FlightPhase> phases,
              const std::filesystem::path& out_dir)
      : name_(std::move(name)),
        phases_(std::move(phases)),
        period_(SimTime::PeriodOfRate(rate_hz)) {
    if (!out_dir.empty()) {
      log_ = std::make_unique<AtomicOutputFile>(out_dir / "sensors" / (name_ + ".csv"));
    }
  }
  std::string name() const override { return name_; }
  SimTime period() const override { return period_; }
  bool RunsInPhase(FlightPhase phase) const override { return phases_.count(phase) > 0; }
  void Finish() override {
    if (log_) log_->Commit();
  }
  long samples() const override { return samples_; }

 protected:
  const std::string& model_name() const { return name_; }
  void WriteRow(const std::string& row) {
    if (log_) log_->stream() << row;
  }
  long samples_ = 0;

 private:
  std::string name_;
  std::set<FlightPhase> phases_;
  SimTime period_;
  std::unique_ptr<AtomicOutputFile> log_;
};

// The beams of a body-mounted sensor in S and in M.
BeamMeasurement MakeBeam(const Eigen::Vector3d& dir_S, const Eigen::Matrix3d& R_MS) {
  BeamMeasurement b;
  b.dir_S = dir_S.normalized();
  b.dir_M = R_MS * b.dir_S;
  return b;
}

class DopplerLidarModel final : public PhasedModel {
 public:
  DopplerLidarModel(std::string name, DopplerLidarConfig config, std::set<FlightPhase> phases,
                    const std::filesystem::path& out_dir, Rng rng)
      : PhasedModel(std::move(name), config.rate_hz, std::move(phases), out_dir),
        ndl_(config, rng) {
    std::string csv = "t_s,velocity_valid";
    for (const char* c : {"truth_vx_S", "truth_vy_S", "truth_vz_S", "measured_vx_S",
                          "measured_vy_S", "measured_vz_S"}) {
      csv += std::string(",") + c + "_mps";
    }
    for (size_t i = 0; i < ndl_.config().beams_S.size(); ++i) {
      csv += fmt::format(
          ",beam{0}_valid,beam{0}_truth_range_m,beam{0}_measured_range_m,"
          "beam{0}_truth_los_mps,beam{0}_measured_los_mps",
          i);
    }
    WriteRow(csv + "\n");
  }
  std::vector<Measurement> Update(SimTime t, const KinematicState& truth,
                                  const TruthExtras& /*extras*/, const ModelContext& ctx) override {
    if (ctx.ray_caster == nullptr) return {};
    BodyMotion motion;
    motion.truth = truth;
    motion.truth.t = t;
    const DopplerLidarSample s = ndl_.CalcSample(motion, *ctx.ray_caster);
    ++samples_;
    std::string csv = Num(s.t.seconds()) + "," + (s.velocity_valid ? "1" : "0");
    for (int k = 0; k < 3; ++k) csv += "," + Num(s.truth_v_S[k]);
    for (int k = 0; k < 3; ++k) csv += "," + Num(s.measured_v_S[k]);
    for (const DopplerBeamSample& b : s.beams) {
      csv += fmt::format(",{},{},{},{},{}", b.valid ? 1 : 0, Num(b.truth_range_m),
                         Num(b.measured_range_m), Num(b.truth_los_mps), Num(b.measured_los_mps));
    }
    WriteRow(csv + "\n");

    const DopplerLidarConfig& c = ndl_.config();
    DopplerLidarMeasurement m;
    m.sensor = model_name();
    m.t = t;
    m.valid = s.velocity_valid;
    m.R_MS = truth.R_MB * c.mounting.X_BS().linear();
    m.p_BS_B = c.mounting.p_BS_B;
    m.v_S_mps = s.measured_v_S;
    m.cov_v_S = s.cov_v_S;
    for (size_t i = 0; i < s.beams.size() && i < c.beams_S.size(); ++i) {
      BeamMeasurement b = MakeBeam(c.beams_S[i], m.R_MS);
      b.valid = s.beams[i].valid;
      b.range_m = s.beams[i].measured_range_m;
      b.range_sigma_m = c.range_noise_sigma_m;
      b.los_velocity_mps = s.beams[i].measured_los_mps;
      b.los_sigma_mps = c.velocity_noise_sigma_mps;
      m.beams.push_back(b);
    }
    return {m};
  }

 private:
  DopplerLidar ndl_;
};

class LaserAltimeterModel final : public PhasedModel {
 public:
  LaserAltimeterModel(std::string name, LaserAltimeterConfig config, std::set<FlightPhase> phases,
                      const std::filesystem::path& out_dir, Rng rng)
      : PhasedModel(std::move(name), config.rate_hz, std::move(phases), out_dir),
        alt_(config, rng) {
    std::string csv = "t_s,valid_beams,truth_height_m,measured_height_m";
    for (size_t i = 0; i < alt_.config().beams_S.size(); ++i) {
      csv += fmt::format(",beam{0}_valid,beam{0}_truth_range_m,beam{0}_measured_range_m", i);
    }
    WriteRow(csv + "\n");
  }
  std::vector<Measurement> Update(SimTime t, const KinematicState& truth,
                                  const TruthExtras& /*extras*/, const ModelContext& ctx) override {
    if (ctx.ray_caster == nullptr || ctx.terrain == nullptr) return {};
    BodyMotion motion;
    motion.truth = truth;
    motion.truth.t = t;
    const LaserAltimeterSample s = alt_.CalcSample(motion, *ctx.ray_caster);
    const double truth_height = ctx.terrain->CalcHeightAboveTerrain(truth.p_MB_M);
    ++samples_;
    std::string csv = fmt::format("{},{},{},{}", Num(s.t.seconds()), s.valid_beams,
                                  Num(truth_height), Num(s.measured_height_m));
    for (const LaserBeamSample& b : s.beams) {
      csv +=
          fmt::format(",{},{},{}", b.valid ? 1 : 0, Num(b.truth_range_m), Num(b.measured_range_m));
    }
    WriteRow(csv + "\n");

    const LaserAltimeterConfig& c = alt_.config();
    LaserAltimeterMeasurement m;
    m.sensor = model_name();
    m.t = t;
    m.valid = s.valid_beams > 0;
    m.R_MS = truth.R_MB * c.mounting.X_BS().linear();
    m.p_BS_B = c.mounting.p_BS_B;
    for (size_t i = 0; i < s.beams.size() && i < c.beams_S.size(); ++i) {
      BeamMeasurement b = MakeBeam(c.beams_S[i], m.R_MS);
      b.valid = s.beams[i].valid;
      b.range_m = s.beams[i].measured_range_m;
      const double r = std::isfinite(b.range_m) ? b.range_m : 0.0;
      b.range_sigma_m = std::hypot(c.range_noise_sigma_m, c.range_noise_fraction * r);
      m.beams.push_back(b);
    }
    return {m};
  }

 private:
  LaserAltimeter alt_;
};

// `sensor:` is the path of the sensor's YAML file or its mapping inline (a
// Monte Carlo campaign inlines a file whose keys it disperses).
template <typename Config>
Config ReadSensorConfig(const ConfigNode& cfg, Config (*load_node)(const ConfigNode&),
                        Config (*load_file)(const std::filesystem::path&)) {
  cfg.Require("sensor");
  if (cfg.HasMap("sensor")) return load_node(cfg.Child("sensor"));
  std::filesystem::path p;
  cfg.ReadPath("sensor", &p);
  return load_file(p);
}

}  // namespace

void RegisterLidarModels(ScheduledModelRegistry* registry) {
  registry->Register("flash_lidar",
                     [](const std::string& name, const ConfigNode& cfg,
                        const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
                       cfg.MarkUsed("type");
                       FlashLidarConfig c =
                           ReadSensorConfig(cfg, &LoadFlashLidarConfig, &LoadFlashLidarConfigFile);
                       ReadModelRate(cfg, &c.rate_hz);
                       const std::set<FlightPhase> phases = ReadModelPhases(cfg, {"approach"});
                       double max_height_m = 2000.0;
                       cfg.Read("max_height_m", &max_height_m);
                       cfg.CheckPositive("max_height_m", max_height_m);
                       int max_frames = 200;
                       cfg.Read("max_frames", &max_frames);
                       cfg.CheckRange("max_frames", max_frames, 0, 100000);
                       std::string pointing = "nadir";
                       cfg.Read("pointing", &pointing);
                       if (pointing != "nadir" && pointing != "body" && pointing != "gimbal") {
                         cfg.Fail("pointing",
                                  "unknown pointing '" + pointing + "' (nadir, body, gimbal)");
                       }
                       GimbalConfig gimbal;
                       if (pointing == "gimbal") {
                         gimbal = LoadGimbalConfig(cfg.Child("gimbal"));
                       } else if (cfg.Has("gimbal")) {
                         cfg.Fail("gimbal", "a gimbal scan needs pointing: gimbal");
                       }
                       cfg.MarkUsed("gimbal");
                       std::vector<double> times;
                       cfg.Read("times_s", &times);
                       for (size_t i = 1; i < times.size(); ++i) {
                         if (!(times[i] > times[i - 1])) cfg.Fail("times_s", "times must increase");
                       }
                       std::string out = "lidar/" + name;
                       cfg.Read("output_dir", &out);
                       cfg.Finish();
                       return std::make_unique<FlashLidarModel>(
                           name, c, phases, max_height_m, max_frames,
                           pointing == "nadir"  ? FlashLidarModel::Pointing::kNadir
                           : pointing == "body" ? FlashLidarModel::Pointing::kBody
                                                : FlashLidarModel::Pointing::kGimbal,
                           gimbal, times, out, ctx.out_dir, ctx.streams->Stream(name));
                     });
  registry->Register("ndl",
                     [](const std::string& name, const ConfigNode& cfg,
                        const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
                       cfg.MarkUsed("type");
                       DopplerLidarConfig c = ReadSensorConfig(cfg, &LoadDopplerLidarConfig,
                                                               &LoadDopplerLidarConfigFile);
                       ReadModelRate(cfg, &c.rate_hz);
                       const std::set<FlightPhase> phases =
                           ReadModelPhases(cfg, {"braking", "approach", "vertical_descent"});
                       cfg.Finish();
                       return std::make_unique<DopplerLidarModel>(name, c, phases, ctx.out_dir,
                                                                  ctx.streams->Stream(name));
                     });
  registry->Register("laser_altimeter",
                     [](const std::string& name, const ConfigNode& cfg,
                        const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
                       cfg.MarkUsed("type");
                       LaserAltimeterConfig c = ReadSensorConfig(cfg, &LoadLaserAltimeterConfig,
                                                                 &LoadLaserAltimeterConfigFile);
                       ReadModelRate(cfg, &c.rate_hz);
                       const std::set<FlightPhase> phases =
                           ReadModelPhases(cfg, {"braking", "approach", "vertical_descent"});
                       cfg.Finish();
                       return std::make_unique<LaserAltimeterModel>(name, c, phases, ctx.out_dir,
                                                                    ctx.streams->Stream(name));
                     });
}

}  // namespace trnsim
