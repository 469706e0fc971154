#pragma once
// The onboard map: the terrain the flight software knows (guidance's site
// height, divert sites, navigation's terrain heights), never the truth
// terrain itself. Either a DEM given in the scenario, or, by default, the
// truth terrain resampled on a coarser grid with its own error model:
//
//   h_map(post i, j) = h_truth(lat_i, lon_j; spacing) + b + n_ij,
//   b ~ N(0, bias_sigma_m) once per run,  n_ij ~ N(0, noise_sigma_m) per post,
//
// bilinear between the posts, with h_truth(; spacing) the truth at the level
// of detail of the map's posts (TerrainSource::CalcHeightAt: over procedural
// detail, the features finer than the posts are left out). The grid is a
// geodetic lat/lon grid with a post on the site and spacing_m there
// (latitude step spacing_m / R, longitude step spacing_m / (R cos lat_site));
// the posts are evaluated on demand (no raster is held), the per-post noise
// is a hash of (seed, i, j), so any query in any order gives the same height.
//
// Scenario block:
//   onboard_map:
//     dem: PATH            # a DEM (env/dem.h); replaces the resampled truth
//     spacing_m: 60        # resampled truth: post spacing (default 2x the truth's finest)
//     bias_sigma_m: 0      # one vertical offset per run
//     noise_sigma_m: 0     # independent per post

#include <cstdint>
#include <filesystem>
#include <string>

#include "env/terrain.h"

namespace trnsim {

struct OnboardMapConfig {
  std::filesystem::path dem;  ///< empty: the truth terrain resampled
  double spacing_m = 0.0;     ///< <= 0: twice the truth terrain's finest spacing
  double bias_sigma_m = 0.0;
  double noise_sigma_m = 0.0;
};

/// The truth terrain resampled with the error model above.
class ResampledTerrain final : public TerrainSource {
 public:
  /// `truth` must outlive this object. bias_m is the drawn offset b;
  /// noise_key seeds the per-post noise.
  ResampledTerrain(const TerrainSource& truth, double site_lat_rad, double site_lon_rad,
                   double spacing_m, double bias_m, double noise_sigma_m, uint64_t noise_key);
  double CalcHeight(double lat_rad, double lon_rad) const override;
  bool Covers(double lat_rad, double lon_rad) const override {
    return truth_.Covers(lat_rad, lon_rad);
  }
  GeoBox bounds() const override { return truth_.bounds(); }
  double resolution_m() const override { return spacing_m_; }
  std::string description() const override;
  /// The height of post (i, j) (i along latitude, j along longitude from the site).
  double CalcPostHeight(int64_t i, int64_t j) const;

 private:
  const TerrainSource& truth_;
  double lat0_, lon0_;
  double dlat_, dlon_;
  double spacing_m_;
  double bias_m_;
  double noise_sigma_m_;
  uint64_t noise_key_;
};

}  // namespace trnsim
