#pragma once
// Sensor faults of a scenario, applied to the measurements the sensor models
// publish, before the flight software sees them (the sensors' own CSV logs
// keep the healthy sample). Times are seconds since PDI (the start of the
// braking phase); an interval includes both ends.
//
// Scenario block (every fault optional):
//   faults:
//     altimeter_dropout: {from_s: 100, to_s: 200}        # altimeter measurements invalid
//     trn_outliers: {from_s: 300, to_s: 320, offset_m: [500, 0, 0]}   # TRN fixes shifted (ENU at
//     the fix) velocimeter_bias_jump: {at_s: 400, bias_mps: [0.5, 0, 0]}       # added (ENU) from
//     at_s on
// `sensor:` in each restricts the fault to one sensor name (default: every
// sensor of the type).

#include <Eigen/Core>

#include <optional>
#include <string>

#include "core/config.h"
#include "core/measurement.h"

namespace trnsim {

struct FaultInterval {
  double from_s = 0.0;
  double to_s = 0.0;
  std::string sensor;  ///< empty: every sensor of the type
};

struct FaultConfig {
  std::optional<FaultInterval> altimeter_dropout;
  std::optional<FaultInterval> trn_outliers;
  Eigen::Vector3d trn_offset_enu_m = Eigen::Vector3d(500.0, 0.0, 0.0);
  std::optional<FaultInterval> velocimeter_bias_jump;  ///< from_s = at_s, to_s = +inf
  Eigen::Vector3d velocimeter_bias_enu_mps = Eigen::Vector3d(0.5, 0.0, 0.0);
  bool empty() const { return !altimeter_dropout && !trn_outliers && !velocimeter_bias_jump; }
};

/// Reads the `faults:` mapping (ConfigError naming the key).
FaultConfig LoadFaultConfig(const ConfigNode& faults);
/// The block as YAML (one line, "faults: {...}"), or "" when there are none.
std::string FormatFaultConfig(const FaultConfig& faults);

/// Applies the faults to measurement `m` taken t_since_pdi_s after PDI
/// (NaN before PDI: no fault applies). Returns whether it changed `m`.
bool ApplyFaults(const FaultConfig& faults, double t_since_pdi_s, Measurement* m);

}  // namespace trnsim
