#pragma once
// The vehicle of the 3DOF descent: mass, main engines and propellant
// (REFERENCE.md, "Vehicles"). RCS thrusters may be listed for completeness;
// the translational simulation does not use them.
//
// YAML (data/vehicles/lsam.yaml):
//   name: LSAM
//   mass_kg: 42284            # in low lunar orbit, propellant included
//   propellant_kg: 17399      # descent propellant at LLO
//   main_engine: {count: 4, thrust_n: 66700, isp_s: 440, throttle_min: 0.10, throttle_max: 1.0}
//   rcs: {count: 16, thrust_n: 445, isp_s: 317}     # optional, unused in 3DOF
//   hda: {footprint_diameter_m: 12, max_slope_deg: 10, max_roughness_m: 0.30}
//                             # optional, read by LoadHdaVehicleConfig (hda/hda.h)
//
// Mass flow at throttle u: mdot = u * count * thrust_n / (isp_s * 9.80665).

#include <filesystem>
#include <string>

#include "core/config.h"
#include "hda/hda.h"

namespace trnsim {

/// Standard gravity for the Isp definition [m/s^2].
constexpr double kStandardGravity_mps2 = 9.80665;
/// Lunar surface gravity used for the "can it land" check [m/s^2].
constexpr double kLunarSurfaceGravity_mps2 = 1.62;

struct EngineConfig {
  int count = 1;
  double thrust_n = 0.0;  ///< per engine, at full throttle
  double isp_s = 0.0;
  double throttle_min = 0.1;
  double throttle_max = 1.0;
};

struct VehicleConfig {
  std::string name;
  double mass_kg = 0.0;        ///< total at the start (LLO), propellant included
  double propellant_kg = 0.0;  ///< usable descent propellant at the start
  EngineConfig main_engine;
  bool has_rcs = false;
  EngineConfig rcs;      ///< listed, unused by the 3DOF dynamics
  HdaVehicleConfig hda;  ///< hazard tolerances (the optional `hda` block)

  double dry_mass_kg() const { return mass_kg - propellant_kg; }
  double max_thrust_n() const {
    return main_engine.count * main_engine.thrust_n * main_engine.throttle_max;
  }
  double min_thrust_n() const {
    return main_engine.count * main_engine.thrust_n * main_engine.throttle_min;
  }
  /// Total thrust at throttle u (fraction of rated thrust).
  double thrust_at(double throttle) const {
    return throttle * main_engine.count * main_engine.thrust_n;
  }
  /// Mass flow [kg/s] for a total thrust [N].
  double mass_flow_kgps(double thrust_n) const {
    return thrust_n / (main_engine.isp_s * kStandardGravity_mps2);
  }
  /// Effective exhaust velocity Isp * g0 [m/s].
  double exhaust_velocity_mps() const { return main_engine.isp_s * kStandardGravity_mps2; }
};

/// Reads and validates a vehicle (keys above; all except rcs required).
/// Throws ConfigError naming the key for: a missing or unknown key, a
/// non-positive mass, thrust or Isp, propellant < 0 or >= the mass, a
/// throttle range outside 0 < min <= max <= 1, or a thrust-to-weight ratio
/// too low to land: full thrust must exceed the lunar weight at touchdown
/// (dry mass x 1.62 m/s^2).
VehicleConfig LoadVehicleConfig(const ConfigNode& node);
VehicleConfig LoadVehicleFile(const std::filesystem::path& path);

}  // namespace trnsim
