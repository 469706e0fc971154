// Scheduled-model adapters for the altimeter and velocimeter of sensors/, and
// the default registry.

#include <cmath>
#include <memory>
#include <optional>
#include <type_traits>

#include "sensors/altimeter.h"
#include "sensors/sensor_log.h"
#include "sensors/velocimeter.h"
#include "sim/camera_model.h"
#include "sim/imu_model.h"
#include "sim/lidar_models.h"
#include "sim/scheduler.h"
#include "sim/trn_model.h"

namespace trnsim {
namespace {

// Sensors sample in the powered descent phases; the altimeter also samples in
// the descent coast once the altitude falls through
// FlightOptions::coast_models_altitude_m (20 km: REFERENCE.md starts the
// altimeter at 20 km truth altitude; it reports valid=false beyond its range).
bool IsDescentPhase(FlightPhase p) {
  return p == FlightPhase::kBraking || p == FlightPhase::kApproach ||
         p == FlightPhase::kVerticalDescent;
}

// Beam direction in M of the altimeter (the local down at the vehicle, or the
// body-fixed boresight on the attitude).
Eigen::Vector3d AltimeterBeamM(const AltimeterConfig& c, const KinematicState& truth) {
  if (c.pointing == AltimeterPointing::kBody) return (truth.R_MB * c.boresight_B).normalized();
  const Geodetic g = Ellipsoid::Moon().CalcGeodetic(truth.p_MB_M);
  return -Ellipsoid::Moon().CalcRotationEnu(g.lat_rad, g.lon_rad).col(2);
}

Measurement ToMeasurement(const std::string& name, const Altimeter& alt, const AltimeterSample& s,
                          const KinematicState& truth) {
  AltimeterMeasurement m;
  m.sensor = name;
  m.t = s.t;
  m.valid = s.valid;
  m.range_m = s.measured_range_m;
  const AltimeterConfig& c = alt.config();
  const double r = std::isfinite(s.measured_range_m) ? s.measured_range_m : 0.0;
  m.sigma_m = std::hypot(c.noise_fraction_sigma * r, c.noise_floor_sigma_m);
  m.dir_M = AltimeterBeamM(c, truth);
  m.dir_B = truth.R_MB.transpose() * m.dir_M;
  return m;
}

Measurement ToMeasurement(const std::string& name, const Velocimeter& vel,
                          const VelocimeterSample& s, const KinematicState& /*truth*/) {
  VelocimeterMeasurement m;
  m.sensor = name;
  m.t = s.t;
  m.valid = s.valid;
  m.v_enu_mps = s.measured_enu_mps;
  m.sigma_mps = Eigen::Vector3d::Constant(vel.config().noise_sigma_mps);
  return m;
}

// A sensor sampled at its rate in the descent phases (and optionally in the
// descent coast); each sample's row (truth and measured) streams to
// sensors/<name>.csv through its Log type, and its measurement goes to the
// flight software.
template <typename Sensor, typename Sample, typename Log>
class LoggedSensorModel final : public ScheduledModel {
 public:
  LoggedSensorModel(std::string name, Sensor sensor, double rate_hz, bool runs_in_coast,
                    const std::filesystem::path& out_dir)
      : name_(std::move(name)),
        sensor_(std::move(sensor)),
        period_(SimTime::PeriodOfRate(rate_hz)),
        runs_in_coast_(runs_in_coast) {
    if (!out_dir.empty()) log_ = std::make_unique<Log>(out_dir / "sensors" / (name_ + ".csv"));
  }
  std::string name() const override { return name_; }
  SimTime period() const override { return period_; }
  bool RunsInPhase(FlightPhase phase) const override {
    return (runs_in_coast_ && phase == FlightPhase::kDescentCoast) || IsDescentPhase(phase);
  }
  std::vector<Measurement> Update(SimTime t, const KinematicState& truth,
                                  const TruthExtras& /*extras*/, const ModelContext& ctx) override {
    KinematicState s = truth;
    s.t = t;
    Sample sample;
    if constexpr (std::is_same_v<Sensor, Velocimeter>) {
      sample = sensor_.CalcSample(s, *ctx.terrain);  // no beam: no ray caster
    } else {
      sample = sensor_.CalcSample(s, *ctx.ray_caster, *ctx.terrain);
    }
    ++samples_;
    if (log_) log_->Append(sample);
    return {ToMeasurement(name_, sensor_, sample, s)};
  }
  void Finish() override {
    if (log_) log_->Commit();
  }
  long samples() const override { return samples_; }

 private:
  std::string name_;
  Sensor sensor_;
  SimTime period_;
  bool runs_in_coast_;
  std::unique_ptr<Log> log_;
  long samples_ = 0;
};

using AltimeterModel = LoggedSensorModel<Altimeter, AltimeterSample, AltimeterLog>;
using VelocimeterModel = LoggedSensorModel<Velocimeter, VelocimeterSample, VelocimeterLog>;

}  // namespace

ScheduledModelRegistry MakeDefaultModelRegistry() {
  ScheduledModelRegistry r;
  r.Register("altimeter",
             [](const std::string& name, const ConfigNode& cfg,
                const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
               cfg.MarkUsed("type");
               const AltimeterConfig c = LoadAltimeterConfig(cfg);
               return std::make_unique<AltimeterModel>(
                   name, Altimeter(c, ctx.streams->Stream(name)), c.rate_hz, true, ctx.out_dir);
             });
  r.Register("velocimeter",
             [](const std::string& name, const ConfigNode& cfg,
                const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
               cfg.MarkUsed("type");
               const VelocimeterConfig c = LoadVelocimeterConfig(cfg);
               return std::make_unique<VelocimeterModel>(
                   name, Velocimeter(c, ctx.streams->Stream(name)), c.rate_hz, false, ctx.out_dir);
             });
  RegisterCameraModel(&r);  // sim/camera_model.h
  RegisterLidarModels(&r);  // sim/lidar_models.h
  RegisterImuModel(&r);     // sim/imu_model.h
  RegisterTrnModel(&r);     // sim/trn_model.h
  return r;
}

}  // namespace trnsim
