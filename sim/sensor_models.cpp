// Scheduled-model adapters for the sensors of sensors/ (altimeter,
// velocimeter) and the default registry.

#include <memory>
#include <optional>
#include <type_traits>

#include "sensors/altimeter.h"
#include "sensors/sensor_log.h"
#include "sensors/velocimeter.h"
#include "sim/camera_model.h"  // camera area
#include "sim/lidar_models.h"  // lidar area
#include "sim/scheduler.h"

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

// A sensor sampled at its rate in the descent phases (and optionally in the
// descent coast), its samples written to sensors/<name>.csv by its Log type.
template <typename Sensor, typename Sample, typename Log>
class LoggedSensorModel final : public ScheduledModel {
 public:
  LoggedSensorModel(std::string name, Sensor sensor, double rate_hz, bool runs_in_coast)
      : name_(std::move(name)),
        sensor_(std::move(sensor)),
        period_(SimTime::PeriodOfRate(rate_hz)),
        runs_in_coast_(runs_in_coast) {}
  std::string name() const override { return name_; }
  SimTime period() const override { return period_; }
  bool RunsInPhase(FlightPhase phase) const override {
    return (runs_in_coast_ && phase == FlightPhase::kDescentCoast) || IsDescentPhase(phase);
  }
  void Update(SimTime t, const KinematicState& truth, const ModelContext& ctx) override {
    KinematicState s = truth;
    s.t = t;
    if constexpr (std::is_same_v<Sensor, Velocimeter>) {
      samples_.push_back(sensor_.CalcSample(s, *ctx.terrain));  // no beam: no ray caster
    } else {
      samples_.push_back(sensor_.CalcSample(s, *ctx.ray_caster, *ctx.terrain));
    }
  }
  void Finish(const std::filesystem::path& out_dir) override {
    if (out_dir.empty()) return;
    Log log(out_dir / "sensors" / (name_ + ".csv"));
    for (const auto& sample : samples_) log.Append(sample);
    log.Commit();
  }
  long samples() const override { return static_cast<long>(samples_.size()); }

 private:
  std::string name_;
  Sensor sensor_;
  SimTime period_;
  bool runs_in_coast_;
  std::vector<Sample> samples_;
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
                   name, Altimeter(c, ctx.streams->Stream(name)), c.rate_hz, true);
             });
  r.Register("velocimeter",
             [](const std::string& name, const ConfigNode& cfg,
                const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
               cfg.MarkUsed("type");
               const VelocimeterConfig c = LoadVelocimeterConfig(cfg);
               return std::make_unique<VelocimeterModel>(
                   name, Velocimeter(c, ctx.streams->Stream(name)), c.rate_hz, false);
             });
  RegisterCameraModel(&r);  // camera area: sim/camera_model.h
  RegisterLidarModels(&r);  // lidar area: sim/lidar_models.h
  return r;
}

}  // namespace trnsim
