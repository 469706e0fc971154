#pragma once
// DEM rasters read through GDAL (PDS3 IMG/LBL, GeoTIFF, ISIS3 cubes, or any
// other GDAL raster on a geographic or equirectangular grid) and GeoTIFF
// writing. GDAL stays inside env/dem.cpp.
//
// Reading honours the band's scale and offset (value = DN * scale + offset,
// computed in double before the float is stored), its no-data value (those
// cells become NaN; their count is logged and returned; a query on a hole is
// NaN), and the product's own reference surface:
//  - `values`: a product may store heights or planetary radii (LDEM_4 through
//    GDAL's PDS driver reports offset 1737400 m, so DN * 0.5 + 1737400 is a
//    radius). auto: radius when the band offset or the median value exceeds
//    1e6 m; radii are turned into heights by subtracting the reference radius.
//  - `reference`: auto reads the SRS: a sphere (semi-major = semi-minor, e.g.
//    LDEM_4's 1737.4 km from the label's A_AXIS_RADIUS) gives kSphere (rows at
//    planetocentric latitude), an ellipsoid equal to the simulation's gives
//    kNone, another ellipsoid gives kEllipsoid. Fallback without an SRS: the
//    geotransform must be in degrees and the heights are taken as above the
//    simulation's ellipsoid (kNone), with a warning in the log.
// Grids: geographic (degrees) or projected Equirectangular / Simple Cylindrical
// with latitude of true scale 0 (checked: the middle pixel must land on the
// linear lat/lon grid); anything else is a DataError. A missing or unreadable
// file is a DataError naming the path.

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "env/geo_raster.h"

namespace trnsim {

class ConfigNode;

enum class DemValueKind { kAuto, kHeight, kRadius };
std::string DemValueKindToString(DemValueKind k);
DemValueKind StringToDemValueKind(std::string_view name);

struct DemConfig {
  std::filesystem::path path;
  Interpolation interpolation = Interpolation::kBilinear;
  /// "auto" (read from the product) or an explicit reference.
  bool reference_auto = true;
  ReferenceSurface reference;  // used when !reference_auto
  DemValueKind values = DemValueKind::kAuto;
  int band = 1;
};

/// Reads the optional DEM keys of `node` into *cfg: interpolation
/// (bilinear|bicubic), reference (auto|none|sphere|ellipsoid), sphere_radius_m,
/// ellipsoid_a_m, ellipsoid_b_m, values (auto|height|radius), band. Does not
/// read the path and does not call Finish().
void ReadDemOptions(const ConfigNode& node, DemConfig* cfg);

/// What was read from a DEM file.
struct DemProduct {
  GeoRaster raster;            // native heights above `reference` (NaN = no-data)
  ReferenceSurface reference;  // as resolved (auto or explicit)
  std::string driver;          // GDAL driver short name ("PDS", "GTiff", "ISIS3")
  int64_t no_data_count = 0;
  double scale = 1.0;
  double offset = 0.0;
  bool values_were_radii = false;
};

/// Reads a DEM raster; throws DataError naming the path.
DemProduct ReadDem(const DemConfig& cfg);
/// Reads a DEM and wraps it as a TerrainSource.
std::unique_ptr<RasterTerrain> LoadDem(const DemConfig& cfg);
/// Convenience: defaults with the given path and interpolation.
std::unique_ptr<RasterTerrain> LoadDem(const std::filesystem::path& path,
                                       Interpolation interp = Interpolation::kBilinear);

struct DemWriteOptions {
  std::string format = "GTiff";  // only GTiff (ISIS3 would declare planetocentric latitude)
  std::map<std::string, std::string> metadata;
};

/// Writes a raster of heights above the simulation's ellipsoid at geodetic
/// lat/lon as float32 in the Moon's geographic coordinates (a GEOGCS in
/// degrees on the simulation's ellipsoid, a = 1738540 m, 1/f = a / (a - b)),
/// NaN as no-data; GTiff tiled with DEFLATE. Written to PATH.partial and
/// renamed (core/output.h CommitFile). Throws DataError naming the path.
void WriteDem(const GeoRaster& raster, const std::filesystem::path& path,
              const DemWriteOptions& options = {});

}  // namespace trnsim
