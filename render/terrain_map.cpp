#include "render/terrain_map.h"

#include "core/errors.h"
#include "core/output.h"

namespace trnsim {

void WriteTerrainMap(const TerrainSource& terrain, const LandingFrame& L, double half_width_m,
                     int n, const std::filesystem::path& path) {
  if (n < 2) throw ConfigError("", 0, "output.terrain_map_points", "must be >= 2");
  if (!(half_width_m > 0.0)) {
    throw ConfigError("", 0, "output.terrain_map_half_width_m", "must be > 0");
  }
  AtomicOutputFile file(path);
  std::ofstream& out = file.stream();
  out << "east_m,north_m,height_m\n";
  const double spacing = 2.0 * half_width_m / (n - 1);
  for (int i_north = 0; i_north < n; ++i_north) {
    const double north = -half_width_m + spacing * i_north;
    for (int i_east = 0; i_east < n; ++i_east) {
      const double east = -half_width_m + spacing * i_east;
      // At the map's own spacing: detail finer than its posts is left out.
      const Geodetic g = L.GeodeticOfL(Eigen::Vector3d(east, north, 0.0));
      const double h = terrain.CalcHeightAt(g.lat_rad, g.lon_rad, spacing);
      out << FormatDouble(east) << ',' << FormatDouble(north) << ',' << FormatDouble(h) << '\n';
    }
  }
  file.Commit();
}

}  // namespace trnsim
