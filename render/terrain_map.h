#pragma once
// A regular grid of terrain heights around a landing site, written as CSV for
// the report's topographic map (trnsim report: plots/topo_map.png).
//
// Format: header "east_m,north_m,height_m", then n*n rows in north-major,
// east-minor order (row k = i_north * n + i_east), east and north spanning
// [-half_width_m, +half_width_m] in the landing frame L, height = terrain height
// above the reference ellipsoid below the point (east, north, 0) of L. Numbers
// are %.17g; the file is written atomically.

#include <filesystem>

#include "env/moon.h"
#include "env/terrain.h"

namespace trnsim {

/// Writes the terrain map (see above). Throws ConfigError (keys of `output:`) unless
/// n >= 2 and half_width_m > 0, DataError when the file
/// cannot be written. Cells outside the terrain's coverage are written as nan.
void WriteTerrainMap(const TerrainSource& terrain, const LandingFrame& L, double half_width_m,
                     int n, const std::filesystem::path& path);

}  // namespace trnsim
