#pragma once
// The flight-software interface's scheduled models: sensors that run at their
// own rate, each publishing typed measurements (core/measurement.h) for the
// flight software and writing the truth behind them to its own log.
//
// How to add a sensor (a scheduled model):
//   1. Implement ScheduledModel: name() (also the output file stem and the
//      RNG stream name), period() (an exact SimTime, e.g.
//      SimTime::PeriodOfRate(rate_hz)), RunsInPhase(phase), IsActive(phase,
//      truth) (a cheap finer gate checked at each tick, e.g. "below 2 km"),
//      Update(t, truth, context) (take the sample: stream its truth record to
//      the model's log under context.out_dir as it goes, and return the
//      measurement(s) for the flight software) and Finish(out_dir) (commit the
//      logs; called once at the end of the flight).
//      sampling(): kTick (default) stops the integrator at the model's ticks
//      in the phases it runs in, so the state at the tick is exact;
//      kDenseOutput samples the integrator's continuous extension between
//      its steps instead (for high-rate models such as the IMU, which would
//      otherwise cut every step short).
//   2. Register a factory under a type name in the registry (see
//      MakeDefaultModelRegistry() in sim/sensor_models.cpp). The scenario's
//      `sensors:` mapping then instantiates it:
//        sensors:
//          altimeter: {rate_hz: 5}            # type = the key
//          nadir_lidar: {type: flash_lidar, rate_hz: 1, ...}
//      The factory receives the model's ConfigNode (with `type` already marked
//      used; call Finish() on it) and a ModelBuildContext.
// How to add a consumer of measurements: subscribe to the flight software's
// MeasurementBus (sim/measurement_bus.h); it delivers every measurement
// published up to a flight-software step, in time order, at that step.
//
// Ticks fall on integer multiples of period() since the epoch (SimTime is
// integer microseconds, so rates never drift); TickSchedule keeps them. At a
// tick the truth state is exact (the integrator stops there); models see
// truth, never the navigation estimate, and never change the dynamics.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/measurement.h"
#include "core/nav_estimate.h"
#include "core/rng.h"
#include "core/sim_time.h"
#include "core/state.h"
#include "env/moon.h"
#include "env/terrain.h"
#include "guidance/phase.h"
#include "render/ray_caster.h"

namespace trnsim {

/// What a model may read at a tick (all references valid during Update).
struct ModelContext {
  FlightPhase phase = FlightPhase::kOrbit;
  const TerrainSource* terrain = nullptr;  ///< truth terrain
  const RayCaster* ray_caster = nullptr;   ///< ray queries against the truth terrain
  /// Over a world with procedural detail: the run's Embree scene at coarse
  /// posts, the outer shell of the imaging sensors' frame scenes
  /// (sim/frame_terrain.h); ray_caster then marches the full surface. Null
  /// otherwise: frames cast on ray_caster.
  const RayCaster* frame_scene = nullptr;
  const LandingFrame* landing_frame = nullptr;
  /// The flight software's latest navigation estimate (onboard knowledge, at
  /// or before the tick); null outside a flight.
  const NavEstimate* estimate = nullptr;
};

/// Truth at a tick, beyond the kinematic state: what the IMU needs.
struct TruthExtras {
  Eigen::Vector3d f_B_mps2 = Eigen::Vector3d::Zero();  ///< specific force (thrust / mass) in B
  double mass_kg = 0.0;
};

enum class ModelSampling {
  kTick,         ///< the integrator stops at the model's ticks
  kDenseOutput,  ///< sampled from the integrator's dense output
};

class ScheduledModel {
 public:
  virtual ~ScheduledModel() = default;
  virtual std::string name() const = 0;
  virtual SimTime period() const = 0;
  virtual bool RunsInPhase(FlightPhase phase) const = 0;
  virtual bool IsActive(FlightPhase /*phase*/, const KinematicState& /*truth*/) const {
    return true;
  }
  virtual ModelSampling sampling() const { return ModelSampling::kTick; }
  /// Takes the sample at t (truth.t == t). Returns the measurements for the
  /// flight software (none, one or several).
  virtual std::vector<Measurement> Update(SimTime t, const KinematicState& truth,
                                          const TruthExtras& extras,
                                          const ModelContext& context) = 0;
  /// Commits the model's outputs (their rows and frames were streamed during
  /// the flight). Called once after the flight ends.
  virtual void Finish() = 0;
  /// Number of samples taken (for logs and tests).
  virtual long samples() const = 0;
  /// Whether the model casts frames (camera, flash LIDAR, TRN camera) rather
  /// than beams: over a world with procedural detail only such models need
  /// the run's Embree scene (ModelContext::frame_scene).
  virtual bool draws_frames() const { return false; }
};

/// Everything a factory may need to build a model.
struct ModelBuildContext {
  const RngStreams* streams = nullptr;
  /// The run folder (outputs stream below it); empty: write nothing.
  std::filesystem::path out_dir;
};

using ScheduledModelFactory = std::function<std::unique_ptr<ScheduledModel>(
    const std::string& name, const ConfigNode& config, const ModelBuildContext& context)>;

class ScheduledModelRegistry {
 public:
  void Register(const std::string& type, ScheduledModelFactory factory);
  bool Has(const std::string& type) const { return factories_.count(type) > 0; }
  std::vector<std::string> types() const;
  /// Builds every model of a `sensors:` mapping (keys are model names; the
  /// type is the `type` key or else the name). Throws ConfigError for an
  /// unknown type (listing the known ones) or a bad model config.
  std::vector<std::unique_ptr<ScheduledModel>> MakeModels(const ConfigNode& sensors,
                                                          const ModelBuildContext& context) const;

 private:
  std::map<std::string, ScheduledModelFactory> factories_;
};

/// Reads a model block's `phases` (a list of phase names; `defaults` when the
/// key is absent). ConfigError naming the key for an unknown phase.
std::set<FlightPhase> ReadModelPhases(const ConfigNode& cfg, std::vector<std::string> defaults);
/// Reads a model block's optional `rate_hz` override into *rate_hz, checked
/// to lie in (0, max_hz].
void ReadModelRate(const ConfigNode& cfg, double* rate_hz, double max_hz = 1000.0);

/// The registry with trnsim's built-in models: altimeter, velocimeter, imu,
/// camera, flash_lidar, ndl, laser_altimeter.
ScheduledModelRegistry MakeDefaultModelRegistry();

/// Smallest multiple of period_us strictly greater than t_us.
int64_t NextMultiple(int64_t t_us, int64_t period_us);

/// The pending ticks of a set of clocks (the flight-software step and the
/// models). Every clock ticks at the integer multiples of its period.
class TickSchedule {
 public:
  TickSchedule() = default;
  explicit TickSchedule(std::vector<int64_t> periods_us) : periods_us_(std::move(periods_us)) {}
  /// Sets every clock's next tick to its first multiple strictly after t_s
  /// (a phase start, which may fall between microseconds).
  void Restart(double t_s);
  /// The earliest pending tick of the clocks with active[i], or `bound`.
  int64_t NextTick(const std::vector<bool>& active, int64_t bound) const;
  /// The clocks whose pending tick is `tick`; their ticks advance by one period.
  std::vector<size_t> TakeDue(int64_t tick);
  size_t size() const { return periods_us_.size(); }
  int64_t next_us(size_t i) const { return next_us_[i]; }

 private:
  std::vector<int64_t> periods_us_;
  std::vector<int64_t> next_us_;
};

}  // namespace trnsim
