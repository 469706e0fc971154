#pragma once
// The files of a hazard map (hda/hda.h), written by `trnsim hda` and by the
// in-loop hda model:
//   result.json    {"status": "ok"|"failed", "reason", "site": {lat_deg, lon_deg,
//                  e_m, n_m, height_m, slope_deg, roughness_m} (when ok),
//                  "grid_resolution_m", "hazard_fraction", ... and, with a truth
//                  score, "truth": {false_negative_rate, false_positive_rate,
//                  confusion counts, site_truly_safe, site_truth_slope_deg,
//                  site_truth_roughness_m}}
//   hazard.tif     1 hazard, 0 safe, NaN no data
//   slope.tif      [deg]; roughness.tif [m] (relief of the cell from its
//                  footprint plane); cost.tif (NaN where no site can be)
//                  float32 GeoTIFFs on the simulation ellipsoid's geographic
//                  CRS (env/dem.h WriteDem), the East/North grid resampled
//                  (nearest cell) onto a lat/lon grid of the same spacing
//   hazard.png     8-bit grey, north up: black no data, dark grey hazard,
//                  light grey safe, the chosen site's footprint circle and the
//                  target's cross in white
// Every file is written under NAME.partial and renamed (core/output.h).
// Latitude/longitude are geodetic on the simulation ellipsoid; e_m/n_m East
// and North in the landing frame L.

#include <filesystem>
#include <string>

#include "env/moon.h"
#include "hda/hda.h"

namespace trnsim {

/// Geodetic latitude/longitude [rad] of the site of `r` (its plane height).
Geodetic CalcHdaSiteGeodetic(const HdaResult& r, const LandingFrame& L);

/// The JSON of result.json (pretty-printed).
std::string MakeHdaResultJson(const HdaResult& r, const LandingFrame& L, const HdaConfig& config,
                              const HdaTruthScore* truth);

/// Writes the files above into `dir` (created when missing). Throws DataError.
void WriteHdaProducts(const std::filesystem::path& dir, const HdaResult& r, const LandingFrame& L,
                      const HdaConfig& config, const HdaTruthScore* truth = nullptr);

}  // namespace trnsim
