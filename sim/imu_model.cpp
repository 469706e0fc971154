#include "sim/imu_model.h"

#include <fmt/format.h>

#include <Eigen/Geometry>

#include <memory>
#include <optional>
#include <set>

#include "core/output.h"
#include "sensors/imu.h"

namespace trnsim {
namespace {

// Ten significant digits: the measured values carry noise far above that.
std::string Num10(double v) { return std::isfinite(v) ? fmt::format("{:.10g}", v) : "nan"; }

class ImuModel final : public ScheduledModel {
 public:
  ImuModel(std::string name, const ImuConfig& config, std::set<FlightPhase> phases,
           const std::filesystem::path& out_dir, Rng rng)
      : name_(std::move(name)), imu_(config, rng), phases_(std::move(phases)) {
    if (!out_dir.empty()) {
      log_ = std::make_unique<AtomicOutputFile>(out_dir / "sensors" / (name_ + ".csv"));
      std::string h = "t_s,dt_s";
      for (const char* q : {"truth_f", "measured_f"})
        for (const char* a : {"x", "y", "z"}) h += fmt::format(",{}{}_B_mps2", q, a);
      for (const char* q : {"truth_w", "measured_w"})
        for (const char* a : {"x", "y", "z"}) h += fmt::format(",{}{}_IB_B_radps", q, a);
      for (const char* a : {"x", "y", "z"}) h += fmt::format(",accel_bias_{}_mps2", a);
      for (const char* a : {"x", "y", "z"}) h += fmt::format(",gyro_bias_{}_radps", a);
      log_->stream() << h << "\n";
    }
  }
  std::string name() const override { return name_; }
  SimTime period() const override { return imu_.period(); }
  bool RunsInPhase(FlightPhase phase) const override { return phases_.count(phase) > 0; }
  ModelSampling sampling() const override { return ModelSampling::kDenseOutput; }

  std::vector<Measurement> Update(SimTime t, const KinematicState& truth, const TruthExtras& extras,
                                  const ModelContext& /*ctx*/) override {
    const Eigen::Matrix3d R_IB = CalcRotationIM(t.seconds()) * truth.R_MB;
    Eigen::Vector3d w_B = truth.R_MB.transpose() * MoonAngularVelocity();
    if (last_) {
      const double dt = (t - last_->first).seconds();
      const Eigen::AngleAxisd d(last_->second.transpose() * R_IB);
      if (dt > 0) w_B = d.angle() * d.axis() / dt;
    }
    last_ = std::make_pair(t, R_IB);
    ImuMeasurement m = imu_.CalcMeasurement(t, extras.f_B_mps2, w_B);
    m.sensor = name_;
    m.R_MB = truth.R_MB;
    ++samples_;
    if (log_) {
      const ImuErrors& e = imu_.errors();
      std::string row = fmt::format("{:.6f},{:.6f}", t.seconds(), m.dt_s);
      for (int k = 0; k < 3; ++k) row += "," + Num10(extras.f_B_mps2[k]);
      for (int k = 0; k < 3; ++k) row += "," + Num10(m.f_B_mps2[k]);
      for (int k = 0; k < 3; ++k) row += "," + Num10(w_B[k]);
      for (int k = 0; k < 3; ++k) row += "," + Num10(m.w_IB_B_radps[k]);
      const Eigen::Vector3d ba = e.accel_total_bias_mps2();
      const Eigen::Vector3d bg = e.gyro_total_bias_radps();
      for (int k = 0; k < 3; ++k) row += "," + Num10(ba[k]);
      for (int k = 0; k < 3; ++k) row += "," + Num10(bg[k]);
      log_->stream() << row << "\n";
    }
    return {m};
  }
  void Finish() override {
    if (log_) log_->Commit();
  }
  long samples() const override { return samples_; }

 private:
  std::string name_;
  Imu imu_;
  std::set<FlightPhase> phases_;
  std::unique_ptr<AtomicOutputFile> log_;
  std::optional<std::pair<SimTime, Eigen::Matrix3d>> last_;
  long samples_ = 0;
};

}  // namespace

void RegisterImuModel(ScheduledModelRegistry* registry) {
  registry->Register("imu",
                     [](const std::string& name, const ConfigNode& cfg,
                        const ModelBuildContext& ctx) -> std::unique_ptr<ScheduledModel> {
                       cfg.MarkUsed("type");
                       ImuConfig c;
                       if (cfg.HasMap("sensor")) {  // inline (Monte Carlo dispersions)
                         c = LoadImuConfig(cfg.Child("sensor"));
                       } else if (cfg.Has("sensor")) {
                         std::filesystem::path p;
                         cfg.ReadPath("sensor", &p);
                         c = LoadImuConfigFile(p);
                       }
                       ReadModelRate(cfg, &c.rate_hz, 10000.0);
                       const std::set<FlightPhase> phases =
                           ReadModelPhases(cfg, {"braking", "approach", "vertical_descent"});
                       cfg.Finish();
                       return std::make_unique<ImuModel>(name, c, phases, ctx.out_dir,
                                                         ctx.streams->Stream(name));
                     });
}

}  // namespace trnsim
