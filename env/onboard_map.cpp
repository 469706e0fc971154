#include "env/onboard_map.h"

#include <fmt/format.h>

#include <cmath>

#include "core/rng.h"

namespace trnsim {

ResampledTerrain::ResampledTerrain(const TerrainSource& truth, double site_lat_rad,
                                   double site_lon_rad, double spacing_m, double bias_m,
                                   double noise_sigma_m, uint64_t noise_key)
    : truth_(truth),
      lat0_(site_lat_rad),
      lon0_(site_lon_rad),
      spacing_m_(spacing_m),
      bias_m_(bias_m),
      noise_sigma_m_(noise_sigma_m),
      noise_key_(noise_key) {
  const double r = Ellipsoid::Moon().a();
  dlat_ = spacing_m / r;
  // Longitude step at the site (bounded near the poles).
  dlon_ = spacing_m / (r * std::max(std::cos(site_lat_rad), 1e-3));
}

double ResampledTerrain::CalcPostHeight(int64_t i, int64_t j) const {
  const double lat = std::clamp(lat0_ + static_cast<double>(i) * dlat_, -kPi / 2, kPi / 2);
  const double lon = lon0_ + static_cast<double>(j) * dlon_;
  // What posts spacing_m apart can hold: over detail at every scale the map
  // is the surface's low-pass, not point samples of its finest rocks.
  double h = truth_.CalcHeightAt(lat, lon, spacing_m_) + bias_m_;
  if (noise_sigma_m_ > 0) {
    // Per-post noise from a generator keyed by (key, i, j).
    const uint64_t key = noise_key_ ^ (static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ull) ^
                         (static_cast<uint64_t>(j) * 0xC2B2AE3D27D4EB4Full);
    Rng rng(key);
    h += noise_sigma_m_ * rng.Normal();
  }
  return h;
}

double ResampledTerrain::CalcHeight(double lat_rad, double lon_rad) const {
  const double u = (lat_rad - lat0_) / dlat_;
  double dl = std::remainder(lon_rad - lon0_, 2.0 * kPi);
  const double v = dl / dlon_;
  const double fu = std::floor(u);
  const double fv = std::floor(v);
  const auto i = static_cast<int64_t>(fu);
  const auto j = static_cast<int64_t>(fv);
  const double a = u - fu;
  const double b = v - fv;
  const double h00 = CalcPostHeight(i, j);
  if (a == 0.0 && b == 0.0) return h00;  // on a post
  const double h10 = CalcPostHeight(i + 1, j);
  const double h01 = CalcPostHeight(i, j + 1);
  const double h11 = CalcPostHeight(i + 1, j + 1);
  return (1 - a) * ((1 - b) * h00 + b * h01) + a * ((1 - b) * h10 + b * h11);
}

std::string ResampledTerrain::description() const {
  return fmt::format(
      "onboard map: truth resampled at {:.1f} m posts (bias {:.3f} m, noise sigma {:.3f} m) of {}",
      spacing_m_, bias_m_, noise_sigma_m_, truth_.description());
}

}  // namespace trnsim
