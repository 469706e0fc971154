#pragma once
// The flight-software scheduler's hook for models that run at their own rate
// (sensors now; the flash-LIDAR and camera frames of later issues).
//
// How to add a scheduled model (e.g. a flash LIDAR taking frames during
// braking and approach):
//   1. Implement ScheduledModel: name() (also the output file stem and the
//      RNG stream name), period() (an exact SimTime, e.g.
//      SimTime::PeriodOfRate(rate_hz)), RunsInPhase(phase) (whether the
//      scheduler must stop the integrator at this model's ticks in that phase;
//      coast phases are integrated in long adaptive steps unless a model asks
//      for them), IsActive(phase, truth) (a cheap finer gate checked at each
//      tick, e.g. "below 2 km"), Update(t, truth, context) (take the sample;
//      keep or stream the results) and Finish(out_dir) (commit output files;
//      called once after touchdown or any other end of the flight).
//   2. Register a factory under a type name in ScheduledModelRegistry (see
//      MakeDefaultModelRegistry() in sim/sensor_models.cpp for the altimeter
//      and velocimeter). The scenario's `sensors:` mapping then instantiates it:
//        sensors:
//          altimeter: {rate_hz: 5}            # type = the key
//          nadir_lidar: {type: flash_lidar, rate_hz: 1, ...}
//      The factory receives the model's ConfigNode (with `type` already marked
//      used; call Finish() on it) and a ModelBuildContext.
// Ticks fall on integer multiples of period() since the epoch (SimTime is
// integer microseconds, so rates never drift). At a tick the truth state is
// exact (the integrator stops there); models see truth only, never the
// navigation estimate, and never change the dynamics.

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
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
  const LandingFrame* landing_frame = nullptr;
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
  virtual void Update(SimTime t, const KinematicState& truth, const ModelContext& context) = 0;
  /// Writes/commits the model's outputs under out_dir (empty: write nothing).
  virtual void Finish(const std::filesystem::path& out_dir) = 0;
  /// Number of samples taken (for logs and tests).
  virtual long samples() const = 0;
};

/// Everything a factory may need to build a model.
struct ModelBuildContext {
  const RngStreams* streams = nullptr;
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

/// The registry with trnsim's built-in models ("altimeter", "velocimeter").
ScheduledModelRegistry MakeDefaultModelRegistry();

}  // namespace trnsim
