#pragma once
// The TRN map database: an orthorectified image of a region (the radiance
// factor I/F the camera's photometry gives under a chosen sun, with cast
// shadows, seen from straight above) and the DEM on the same grid, so that a
// map pixel gives a 3-D point in M.
//
// Grid: a geodetic latitude/longitude grid centred on the map centre with
// square cells of gsd_m there (env/geo_raster.h MakeLocalGrid): map pixel
// (x, y) = (column, row) is the post at lon = lon0 + x dlon, lat = lat0 + y
// dlat, row 0 north. Heights are above the simulation's ellipsoid.
//
// Shading: per post, I/F = CalcRadianceFactor (render/photometry.h) with the
// DEM's normal (central differences), the viewer at the zenith and the sun
// direction of (azimuth, elevation) at the centre (parallel rays). Cast
// shadows by a horizon sweep on the DEM toward the sun: a post is in shadow
// when any DEM height along the sun's azimuth, lowered by the curvature drop
// d^2 / (2 R), rises above the sun ray d tan(elevation).
//
// On disk (WriteMapDatabase): MAPDIR/ortho.tif (float32 I/F, GeoTIFF in the
// Moon's geographic coordinates, the same georeferencing as env/dem.h's
// WriteDem), MAPDIR/ortho.png (8-bit, scaled to the 99.9th percentile),
// MAPDIR/dem.tif (heights), MAPDIR/map.json (grid, frame, sun, photometry,
// source).

#include <Eigen/Core>

#include <filesystem>
#include <string>

#include "env/geo_raster.h"
#include "env/moon.h"
#include "env/terrain.h"
#include "render/photometry.h"
#include "trn/registration.h"

namespace trnsim::trn {

struct MapConfig {
  double center_lat_rad = 0.0;
  double center_lon_rad = 0.0;
  double size_east_m = 12000.0;
  double size_north_m = 12000.0;
  double gsd_m = 12.0;
  double sun_azimuth_rad = 90.0 * kDegToRad;  ///< from North toward East
  double sun_elevation_rad = 20.0 * kDegToRad;
  bool shadows = true;
  PhotometryConfig photometry;
  /// Throws ConfigError naming the field (size-m, gsd-m, sun-el...).
  void Validate() const;
};

class MapDatabase {
 public:
  MapDatabase(MapConfig config, GeoRaster ortho, GeoRaster dem, std::string source);

  const MapConfig& config() const { return config_; }
  const GeoGrid& grid() const { return ortho_.grid(); }
  const GeoRaster& ortho() const { return ortho_; }
  const GeoRaster& dem() const { return dem_; }
  const std::string& source() const { return source_; }
  /// The landing frame at the map centre.
  LandingFrame CalcCenterFrame() const { return {config_.center_lat_rad, config_.center_lon_rad}; }

  /// The orthoimage as a registration map.
  GrayImage CalcMapImage() const;
  /// Geodetic point of map pixel (x, y), height from the DEM (bilinear).
  Geodetic CalcGeodetic(double x_px, double y_px) const;
  /// p_MQ_M of the terrain point at map pixel (x, y); NaN outside the DEM.
  Eigen::Vector3d CalcPointM(double x_px, double y_px) const;
  /// Map pixel (x, y) of a geodetic (lat, lon).
  Eigen::Vector2d CalcPixel(double lat_rad, double lon_rad) const;
  /// Map pixel below a point of M (its geodetic lat, lon).
  Eigen::Vector2d CalcPixelOfPoint(const Eigen::Vector3d& p_MQ_M) const;

 private:
  MapConfig config_;
  GeoRaster ortho_;
  GeoRaster dem_;
  std::string source_;
};

/// Renders the map of `terrain` (see the header comment). Throws DataError
/// when the terrain does not cover the whole grid.
MapDatabase RenderMapDatabase(const TerrainSource& terrain, const MapConfig& config);

/// Writes MAPDIR (created) as described above; files are written atomically.
void WriteMapDatabase(const MapDatabase& map, const std::filesystem::path& dir);
/// Reads a MAPDIR written by WriteMapDatabase. Throws DataError.
MapDatabase ReadMapDatabase(const std::filesystem::path& dir);

}  // namespace trnsim::trn
