#pragma once
// A descent scenario: YAML -> validated ScenarioConfig. Every key is checked
// (unknown keys fail naming file, line and key); paths resolve against the
// scenario file's folder.
//
//   name: nominal_lsam
//   seed: 1                      # RNG streams (core/rng.h)
//   nav: {mode: perfect}         # the flight software's navigation source (nav/nav_source.h;
//                                # mode: filter with the keys of nav/nav_filter.h)
//   onboard_map: {spacing_m: 60, noise_sigma_m: 0}   # env/onboard_map.h; or {dem: PATH}
//   divert: {at_height_m: 500, site_en_m: [0, 100]}   # optional (sim/flight.h)
//   faults: {altimeter_dropout: {from_s: 100, to_s: 200}}   # optional (sim/faults.h)
//   vehicle: ../vehicles/lsam.yaml
//   site: {lat_deg: 0.0, lon_deg: 23.5}
//   gravity: {model: builtin, degree: -1, targeting_degree: 8}   # point-mass | builtin | PATH.cof
//   terrain: {...}               # env/terrain_stack.h; procedural layers default to the site
//   orbit: {altitude_m: 100000, initial_phase_deg: 240}
//   deorbit: {burn: impulsive, delta_v_mps: 18}                   # or burn: finite
//   pdi: {altitude_m: 19300}
//   guidance: {...}              # guidance/descent_guidance.h
//   targeting: {...}             # sim/targeter.h
//   sensors: {altimeter: {rate_hz: 5}, velocimeter: {rate_hz: 5}}
//   output: {rate_hz: 1, terrain_map_half_width_m: 15000, terrain_map_points: 121}
//   limits: {max_flight_time_s: 30000, max_touchdown_vertical_speed_mps: 3, ...}
//   reference: {landed_mass_kg: 27155, descent_propellant_kg: 15129}   # optional
//
// `reference:` holds the numbers a run is compared with (REFERENCE.md for the
// LSAM); summary.json carries a `reference` block only when the scenario has one.
// FormatResolvedScenario writes every value back (defaults included, file
// paths absolute, angles as the exact degrees read), so that
// `trnsim run DIR/config.resolved.yaml` replays the run byte for byte.

#include <filesystem>
#include <optional>
#include <string>

#include "core/config.h"
#include "env/onboard_map.h"
#include "env/terrain_stack.h"
#include "guidance/descent_guidance.h"
#include "nav/nav_filter.h"
#include "sim/faults.h"
#include "sim/flight.h"
#include "sim/targeter.h"
#include "sim/vehicle.h"

namespace trnsim {

struct GravityChoice {
  std::string spec = "builtin";  ///< "point-mass", "builtin" or a resolved file path
  int degree = -1;               ///< -1: all of the model
  int targeting_degree = 8;      ///< the targeter's (cheaper) truncation of the same field
};

struct OutputConfig {
  double rate_hz = 1.0;
  double terrain_map_half_width_m = 15000.0;
  int terrain_map_points = 121;
};

/// Reference values a run is compared with (summary.json "reference").
struct ReferenceValues {
  std::optional<double> landed_mass_kg;
  std::optional<double> descent_propellant_kg;
};

struct ScenarioConfig {
  std::string name = "scenario";
  std::string source;  ///< file name (or "<embedded nominal>")
  uint64_t seed = 1;
  uint64_t run_index = 0;
  NavMode nav_mode = NavMode::kPerfect;
  NavFilterConfig nav_filter;  ///< mode filter: the estimator and its models
  OnboardMapConfig onboard_map;
  std::optional<DivertRequest> divert;
  FaultConfig faults;  ///< sensor faults (sim/faults.h); none by default
  std::filesystem::path vehicle_path;
  VehicleConfig vehicle;
  double site_lat_rad = 0.0;
  double site_lon_rad = 0.0;
  GravityChoice gravity;
  TerrainStackConfig terrain;
  OrbitConfig orbit;
  FlightOptions flight;
  DescentGuidanceConfig guidance;
  TargetingConfig targeting;
  double deorbit_delta_v_mps = 18.0;
  std::optional<ConfigNode> sensors;  ///< the `sensors:` mapping (built by the registry)
  std::optional<ConfigNode> hda;      ///< the `hda:` mapping (sim/hda_model.h)
  OutputConfig output;
  std::optional<ReferenceValues> reference;  ///< absent: no comparison in summary.json
};

/// Loads and validates a scenario (throws ConfigError / DataError).
ScenarioConfig LoadScenario(const ConfigNode& root);
ScenarioConfig LoadScenarioFile(const std::filesystem::path& path);
/// The nominal LSAM scenario embedded in the binary (procedural terrain at an
/// equatorial site, builtin gravity; the vehicle inline).
const char* EmbeddedNominalScenarioYaml();
ScenarioConfig LoadEmbeddedNominalScenario();

/// The resolved configuration as YAML (every value, defaults included).
std::string FormatResolvedScenario(const ScenarioConfig& s);

}  // namespace trnsim
