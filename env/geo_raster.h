#pragma once
// An in-memory raster of heights on a regular latitude/longitude grid, with
// bilinear and bicubic interpolation, longitude wrap for global rasters and a
// well-defined surface at the poles.
//
// Geometry: post (row r, col c) sits at the pixel centre
//   lat = lat0_rad + r * dlat_rad,  lon = lon0_rad + c * dlon_rad
// (dlat_rad may be negative: row 0 north, as in GeoTIFF and PDS; dlon_rad > 0).
// Values are float heights [m]; NaN marks no-data.
//
// Coverage: a regional raster covers the box of its posts (interpolation is
// defined between posts; the half pixel beyond the outer posts is outside). A
// raster whose columns span 360 deg wraps in longitude. A raster whose outer
// row lies within one row spacing of a pole (e.g. LDEM_4's 89.875 deg) is
// extended to that pole: between the outer row and the pole the height is
// blended linearly in latitude from the row's interpolated value to the mean of
// that row (the pole value), so the surface is finite, single-valued and
// continuous at exactly +-90 deg. Latitudes beyond +-90 deg (as finite
// differences near a pole produce) are reflected across the pole (lat' =
// +-pi - lat, lon' = lon + pi).
//
// Interpolation: bilinear (exact for functions a + b x + c y + d x y of the grid
// coordinates) and bicubic convolution (Keys, a = -0.5, Catmull-Rom; exact for
// quadratics). A query whose 2x2 neighbourhood holds a NaN returns NaN; bicubic
// falls back to bilinear when only its outer 4x4 ring touches a NaN. At a
// regional raster's edge the bicubic stencil clamps to the edge posts.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "env/moon.h"
#include "env/terrain.h"

namespace trnsim {

enum class Interpolation { kBilinear, kBicubic };
std::string InterpolationToString(Interpolation interp);
/// "bilinear" or "bicubic"; throws std::invalid_argument otherwise.
Interpolation StringToInterpolation(std::string_view name);

/// Geometry of a lat/lon raster (pixel-centre registration).
struct GeoGrid {
  int rows = 0;
  int cols = 0;
  double lat0_rad = 0.0;  // latitude of row 0's posts
  double lon0_rad = 0.0;  // longitude of column 0's posts
  double dlat_rad = 0.0;  // row step (signed, nonzero)
  double dlon_rad = 0.0;  // column step (> 0)

  double lat_of_row(double r) const { return lat0_rad + r * dlat_rad; }
  double lon_of_col(double c) const { return lon0_rad + c * dlon_rad; }
};

/// A grid centred on (lat, lon) covering size_east_m x size_north_m with square
/// cells of res_m at the centre (local equirectangular scale: meridian radius of
/// curvature M for latitude, N cos(lat) for longitude). rows = round(size/res).
GeoGrid MakeLocalGrid(double lat_rad, double lon_rad, double size_east_m, double size_north_m,
                      double res_m, const Ellipsoid& ellipsoid = Ellipsoid::Moon());

class GeoRaster {
 public:
  GeoRaster() = default;
  /// Throws std::invalid_argument on bad geometry (rows or cols < 2, dlat = 0, dlon <= 0).
  explicit GeoRaster(const GeoGrid& grid, float fill = 0.0f);

  const GeoGrid& grid() const { return grid_; }
  int rows() const { return grid_.rows; }
  int cols() const { return grid_.cols; }
  float at(int r, int c) const { return data_[static_cast<size_t>(r) * grid_.cols + c]; }
  float& at(int r, int c) { return data_[static_cast<size_t>(r) * grid_.cols + c]; }
  const std::vector<float>& data() const { return data_; }
  std::vector<float>& mutable_data() { return data_; }

  /// Whether the columns span the full 360 deg (longitude wraps).
  bool wraps_longitude() const { return wraps_; }
  /// Whether the raster is extended to the north (south) pole.
  bool reaches_north_pole() const { return north_pole_; }
  bool reaches_south_pole() const { return south_pole_; }

  /// Latitude/longitude box of the coverage (see the header comment).
  GeoBox bounds() const;
  bool Covers(double lat_rad, double lon_rad) const;
  /// Interpolated value at (lat, lon) in the raster's own coordinates; NaN
  /// outside coverage or on a hole.
  double Sample(double lat_rad, double lon_rad, Interpolation interp) const;
  /// Number of NaN cells.
  int64_t CountNoData() const;
  /// Smallest of the row and column spacings [m] at the centre of coverage on
  /// a sphere of the given radius.
  double CalcSpacing_m(double radius_m) const;

  /// Recomputes the wrap/pole flags and pole values after editing the data.
  void Update();

 private:
  // Continuous grid coordinates (row v, column u) of (lat, lon) after pole
  // reflection; returns false outside coverage. *pole_t in [0, 1] is the blend
  // towards the pole value, *pole_value that value.
  bool ToGrid(double lat, double lon, double* v, double* u, double* pole_t,
              double* pole_value) const;
  double Bilinear(double v, double u) const;
  double Bicubic(double v, double u) const;
  int WrapCol(int c) const;

  GeoGrid grid_;
  std::vector<float> data_;
  bool wraps_ = false;
  bool north_pole_ = false;
  bool south_pole_ = false;
  double north_pole_value_ = 0.0;
  double south_pole_value_ = 0.0;
};

/// The surface a product's heights are measured from, and the latitude its
/// rows use.
///  - kNone: heights are already above the simulation's ellipsoid
///    (Ellipsoid::Moon()) at geodetic latitude; no conversion.
///  - kSphere: heights above a sphere of `equatorial_radius_m` (= polar) at
///    planetocentric latitude (LOLA LDEM products: 1737.4 km).
///  - kEllipsoid: heights above the ellipsoid (a, b) along its normal, at its
///    geodetic latitude; an ellipsoid equal to the simulation's (within 1 mm) is
///    the same as kNone.
struct ReferenceSurface {
  enum class Kind { kNone, kSphere, kEllipsoid };
  Kind kind = Kind::kNone;
  double equatorial_radius_m = 0.0;
  double polar_radius_m = 0.0;

  static ReferenceSurface None() { return {}; }
  static ReferenceSurface Sphere(double radius_m) { return {Kind::kSphere, radius_m, radius_m}; }
  static ReferenceSurface OfEllipsoid(double a_m, double b_m) {
    return {Kind::kEllipsoid, a_m, b_m};
  }
  /// True when no conversion is needed (kNone or the simulation's ellipsoid).
  bool IsSimulationEllipsoid() const;
  std::string ToString() const;  // "none", "sphere R=1737400 m", ...
};
std::string ReferenceKindToString(ReferenceSurface::Kind kind);
/// "none", "sphere" or "ellipsoid"; throws std::invalid_argument otherwise.
ReferenceSurface::Kind StringToReferenceKind(std::string_view name);

/// A TerrainSource over an in-memory GeoRaster whose values are heights above
/// `reference` at the reference's own latitude. CalcHeight(lat, lon) takes the
/// geodetic latitude on the simulation's ellipsoid and returns the geodetic
/// altitude of the product's surface point on the ellipsoid normal through
/// (lat, lon): for a sphere reference it solves |C + H n| = R + h(psi) for H
/// (C the ellipsoid point, n its normal, psi the planetocentric latitude of
/// C + H n) by fixed-point iteration on psi (converges to < 0.1 mm in 2-3
/// passes: psi moves by ~H * 3e-4 / R per pass); for another ellipsoid it does
/// the same with that ellipsoid's geodetic latitude and height.
class RasterTerrain final : public TerrainSource {
 public:
  RasterTerrain(GeoRaster raster, ReferenceSurface reference, Interpolation interp,
                std::string description);

  double CalcHeight(double lat_rad, double lon_rad) const override;
  bool Covers(double lat_rad, double lon_rad) const override;
  GeoBox bounds() const override;
  double resolution_m() const override { return resolution_m_; }
  std::string description() const override { return description_; }
  const GeoRaster* ellipsoidal_raster() const override { return identity_ ? &raster_ : nullptr; }

  /// The product's value interpolated at its own (latitude, longitude): the
  /// height above its reference surface (no conversion).
  double CalcNativeHeight(double native_lat_rad, double lon_rad) const {
    return raster_.Sample(native_lat_rad, lon_rad, interp_);
  }
  /// The product's latitude of the ellipsoid point at geodetic `lat_rad` (h = 0).
  double CalcNativeLatitude(double lat_rad) const;

  const GeoRaster& raster() const { return raster_; }
  const ReferenceSurface& reference() const { return reference_; }
  Interpolation interpolation() const { return interp_; }
  void set_interpolation(Interpolation interp) { interp_ = interp; }

 private:
  GeoRaster raster_;
  ReferenceSurface reference_;
  Interpolation interp_;
  std::string description_;
  bool identity_ = true;
  double resolution_m_ = 1.0;
  Ellipsoid native_;  // the reference as an ellipsoid (a = b for a sphere)
};

/// Samples any terrain source onto a grid (heights above the simulation's
/// ellipsoid; NaN where the source has none). For building meshes of a stack.
GeoRaster SampleTerrain(const TerrainSource& source, const GeoGrid& grid);
/// The same for posts `spacing_m` apart (TerrainSource::CalcHeightAt): over
/// procedural detail, what such posts hold, from tiles made once each
/// (PrefetchGrid over `threads`), not point samples of the finest level.
GeoRaster SampleTerrain(const TerrainSource& source, const GeoGrid& grid, double spacing_m,
                        int threads = 1);

}  // namespace trnsim
