#pragma once
// Monte Carlo dispersions: the scenario's `dispersions:` block, drawn per run.
//
//   dispersions:
//     vehicle.mass_kg: {normal: {mean: 42284, sigma: 100}}
//     site.lat_deg: {uniform: {min: -0.01, max: 0.01}}
//     terrain.layers.0.procedural.seed: {uniform: {min: 1, max: 1000000}}
//     sensors.altimeter.bias_sigma_m: {fixed: 2.0}
//
// A key is a dotted path into the scenario's YAML tree (integer components
// index lists; a component holding the path of a YAML file, such as
// `vehicle: ../vehicles/lsam.yaml` or a sensor's `sensor:` file, is read into
// the tree so that keys inside it can be dispersed). Run i of a campaign
// draws every parameter from RngStreams(seed, i).Stream("dispersions/" + key),
// sets the drawn values into a copy of the tree and loads that tree with
// LoadScenario: run i is a pure function of (scenario, seed, i).
//
// Integer parameters (`integer: true`, implied for keys named `seed` or
// `*_seed`): a normal draw is rounded; a uniform one is uniform over the
// integers min..max (both included).
//
// Errors (ConfigError naming `dispersions.<key>`): a key that is not in the
// scenario (or that the scenario loader rejects), a negative sigma, min > max,
// or not exactly one of normal / uniform / fixed.

#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"

namespace trnsim {

enum class DispersionKind { kNormal, kUniform, kFixed };
const char* DispersionKindToString(DispersionKind k);

struct Dispersion {
  std::string key;  ///< dotted scenario path
  DispersionKind kind = DispersionKind::kFixed;
  double a = 0.0;             ///< normal: mean; uniform: min; fixed: the value when numeric
  double b = 0.0;             ///< normal: sigma; uniform: max
  std::string fixed_text;     ///< fixed: the value as written
  bool fixed_numeric = true;  ///< fixed: whether the value is a number
  bool integer = false;       ///< draws are whole numbers
};

/// The `dispersions:` mapping of a scenario root (empty when absent); checks
/// the distributions (not yet the keys: see ApplyDispersions).
std::vector<Dispersion> LoadDispersions(const ConfigNode& root);

/// One drawn parameter: its key and the value set into the tree (as text).
struct DrawnValue {
  std::string key;
  std::string text;
  double value = 0.0;  ///< NaN for a non-numeric fixed value
};

/// The draw of one parameter for run `run_index`.
double DrawDispersion(const Dispersion& d, uint64_t seed, uint64_t run_index);

/// A copy of `root` with run_index set and every dispersion drawn and set;
/// `drawn` (optional) receives the values in the order of the block.
ConfigNode ApplyDispersions(const ConfigNode& root, const std::vector<Dispersion>& dispersions,
                            uint64_t run_index, std::vector<DrawnValue>* drawn = nullptr);

}  // namespace trnsim
