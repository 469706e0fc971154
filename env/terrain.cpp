#include "env/terrain.h"

#include <cmath>

namespace trnsim {

Eigen::Vector3d TerrainSource::CalcNormalEnu(double lat, double lon) const {
  // Central differences over one grid spacing on the ellipsoid's local scale.
  const Ellipsoid& e = Ellipsoid::Moon();
  const double r = e.CalcSurfaceRadius(lat);
  const double ds = resolution_m();
  const double dlat = ds / r;
  const double coslat = std::max(std::cos(lat), 1e-9);
  const double dlon = ds / (r * coslat);
  const double dhdx = (CalcHeight(lat, lon + dlon) - CalcHeight(lat, lon - dlon)) / (2.0 * ds);
  const double dhdy = (CalcHeight(lat + dlat, lon) - CalcHeight(lat - dlat, lon)) / (2.0 * ds);
  return Eigen::Vector3d(-dhdx, -dhdy, 1.0).normalized();
}

double TerrainSource::CalcHeightBelow(const LandingFrame& L, const Eigen::Vector3d& p_LQ_L) const {
  const Geodetic g = L.GeodeticOfL(p_LQ_L);
  return CalcHeight(g.lat_rad, g.lon_rad);
}

double TerrainSource::CalcHeightAboveTerrain(const Eigen::Vector3d& p_MQ_M) const {
  const Geodetic g = Ellipsoid::Moon().CalcGeodetic(p_MQ_M);
  return g.alt_m - CalcHeight(g.lat_rad, g.lon_rad);
}

}  // namespace trnsim
