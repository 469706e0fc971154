#include "env/terrain.h"

#include <algorithm>
#include <cmath>

namespace trnsim {

namespace {
// Slope from heights at -d_m, 0, +d_m (lo/hi), central where both sides exist,
// one-sided at a coverage edge, 0 when neither side exists.
double Slope(double h_lo, double h0, double h_hi, double d_lo_m, double d_hi_m) {
  const bool lo = std::isfinite(h_lo) && d_lo_m > 0, hi = std::isfinite(h_hi) && d_hi_m > 0;
  if (lo && hi) return (h_hi - h_lo) / (d_lo_m + d_hi_m);
  if (hi && std::isfinite(h0)) return (h_hi - h0) / d_hi_m;
  if (lo && std::isfinite(h0)) return (h0 - h_lo) / d_lo_m;
  return 0.0;
}
}  // namespace

Eigen::Vector3d TerrainSource::CalcNormalEnu(double lat, double lon) const {
  // Differences over one grid spacing on the ellipsoid's local scale: central
  // inside coverage, one-sided at its edges and where a step would cross a pole.
  const Ellipsoid& e = Ellipsoid::Moon();
  const double r = e.CalcSurfaceRadius(lat);
  const double ds = resolution_m();
  const double dlat = ds / r;
  const double coslat = std::max(std::cos(lat), 1e-9);
  const double dlon = ds / (r * coslat);
  const double h0 = CalcHeight(lat, lon);
  const double dhdx = Slope(CalcHeight(lat, lon - dlon), h0, CalcHeight(lat, lon + dlon), ds, ds);
  const double lat_hi = std::min(lat + dlat, kPi / 2), lat_lo = std::max(lat - dlat, -kPi / 2);
  const double dhdy = Slope(CalcHeight(lat_lo, lon), h0, CalcHeight(lat_hi, lon),
                            (lat - lat_lo) * r, (lat_hi - lat) * r);
  return Eigen::Vector3d(-dhdx, -dhdy, 1.0).normalized();
}

double TerrainSource::CalcHeightBelow(const LandingFrame& L, const Eigen::Vector3d& p_LQ_L) const {
  const Geodetic g = L.GeodeticOfL(p_LQ_L);
  return CalcHeight(g.lat_rad, g.lon_rad);
}

double TerrainSource::CalcHeightAboveTerrain(const Eigen::Vector3d& p_MQ_M) const {
  const Geodetic g = Ellipsoid::Moon().CalcGeodetic(p_MQ_M);
  if (has_levels_of_detail()) {
    constexpr double kLod = 0.01;
    const double res = resolution_m();
    const double coarse = g.alt_m - CalcHeightAt(g.lat_rad, g.lon_rad, std::max(res, 1000.0));
    if (kLod * coarse > res) return g.alt_m - CalcHeightAt(g.lat_rad, g.lon_rad, kLod * coarse);
  }
  return g.alt_m - CalcHeight(g.lat_rad, g.lon_rad);
}

}  // namespace trnsim
