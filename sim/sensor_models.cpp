// Scheduled-model adapters for the sensors of sensors/ (altimeter,
// velocimeter) and the default registry.

#include <memory>
#include <optional>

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

class AltimeterModel final : public ScheduledModel {
 public:
  AltimeterModel(std::string name, const AltimeterConfig& config, Rng rng)
      : name_(std::move(name)),
        sensor_(config, rng),
        period_(SimTime::PeriodOfRate(config.rate_hz)) {}
  std::string name() const override { return name_; }
  SimTime period() const override { return period_; }
  bool RunsInPhase(FlightPhase phase) const override {
    return phase == FlightPhase::kDescentCoast || IsDescentPhase(phase);
  }
  void Update(SimTime t, const KinematicState& truth, const ModelContext& ctx) override {
    KinematicState s = truth;
    s.t = t;
    samples_.push_back(sensor_.CalcSample(s, *ctx.ray_caster, *ctx.terrain));
  }
  void Finish(const std::filesystem::path& out_dir) override {
    if (out_dir.empty()) return;
    AltimeterLog log(out_dir / "sensors" / (name_ + ".csv"));
    for (const auto& s : samples_) log.Append(s);
    log.Commit();
  }
  long samples() const override { return static_cast<long>(samples_.size()); }

 private:
  std::string name_;
  Altimeter sensor_;
  SimTime period_;
  std::vector<AltimeterSample> samples_;
};

class VelocimeterModel final : public ScheduledModel {
 public:
  VelocimeterModel(std::string name, const VelocimeterConfig& config, Rng rng)
      : name_(std::move(name)),
        sensor_(config, rng),
        period_(SimTime::PeriodOfRate(config.rate_hz)) {}
  std::string name() const override { return name_; }
  SimTime period() const override { return period_; }
  bool RunsInPhase(FlightPhase phase) const override { return IsDescentPhase(phase); }
  void Update(SimTime t, const KinematicState& truth, const ModelContext& ctx) override {
    KinematicState s = truth;
    s.t = t;
    samples_.push_back(sensor_.CalcSample(s, *ctx.ray_caster, *ctx.terrain));
  }
  void Finish(const std::filesystem::path& out_dir) override {
    if (out_dir.empty()) return;
    VelocimeterLog log(out_dir / "sensors" / (name_ + ".csv"));
    for (const auto& s : samples_) log.Append(s);
    log.Commit();
  }
  long samples() const override { return static_cast<long>(samples_.size()); }

 private:
  std::string name_;
  Velocimeter sensor_;
  SimTime period_;
  std::vector<VelocimeterSample> samples_;
};

}  // namespace

ScheduledModelRegistry MakeDefaultModelRegistry() {
  ScheduledModelRegistry r;
  r.Register("altimeter",
             [](const std::string& name, const ConfigNode& cfg,
                const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
               cfg.MarkUsed("type");
               return std::make_unique<AltimeterModel>(name, LoadAltimeterConfig(cfg),
                                                       ctx.streams->Stream(name));
             });
  r.Register("velocimeter",
             [](const std::string& name, const ConfigNode& cfg,
                const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
               cfg.MarkUsed("type");
               return std::make_unique<VelocimeterModel>(name, LoadVelocimeterConfig(cfg),
                                                         ctx.streams->Stream(name));
             });
  RegisterCameraModel(&r);  // camera area: sim/camera_model.h
  RegisterLidarModels(&r);  // lidar area: sim/lidar_models.h
  return r;
}

}  // namespace trnsim
