#include "env/dem.h"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <fmt/format.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <new>
#include <stdexcept>

#include "core/config.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/memory.h"
#include "core/output.h"

namespace trnsim {

std::string DemValueKindToString(DemValueKind k) {
  switch (k) {
    case DemValueKind::kAuto:
      return "auto";
    case DemValueKind::kHeight:
      return "height";
    case DemValueKind::kRadius:
      return "radius";
  }
  return "auto";
}

DemValueKind StringToDemValueKind(std::string_view name) {
  if (name == "auto") return DemValueKind::kAuto;
  if (name == "height") return DemValueKind::kHeight;
  if (name == "radius") return DemValueKind::kRadius;
  throw std::invalid_argument("unknown DEM value kind '" + std::string(name) +
                              "' (expected auto, height or radius)");
}

void ReadDemOptions(const ConfigNode& node, DemConfig* cfg) {
  std::string interp = InterpolationToString(cfg->interpolation);
  node.Read("interpolation", &interp);
  try {
    cfg->interpolation = StringToInterpolation(interp);
  } catch (const std::invalid_argument& e) {
    node.Fail("interpolation", e.what());
  }
  std::string ref = "auto";
  node.Read("reference", &ref);
  if (ref == "auto") {
    cfg->reference_auto = true;
    for (const char* k : {"sphere_radius_m", "ellipsoid_a_m", "ellipsoid_b_m"}) {
      if (node.Has(k))
        node.Fail(k, "only allowed with an explicit reference (sphere or ellipsoid)");
    }
  } else {
    cfg->reference_auto = false;
    try {
      cfg->reference.kind = StringToReferenceKind(ref);
    } catch (const std::invalid_argument& e) {
      node.Fail("reference", std::string(e.what()) + " or auto");
    }
    if (cfg->reference.kind == ReferenceSurface::Kind::kSphere) {
      double r = MoonConstants::kLolaSphereRadius_m;
      node.Read("sphere_radius_m", &r);
      node.CheckRange("sphere_radius_m", r, 1.0e6, 3.0e6);
      cfg->reference = ReferenceSurface::Sphere(r);
    } else if (cfg->reference.kind == ReferenceSurface::Kind::kEllipsoid) {
      double a = Ellipsoid::Moon().a(), b = Ellipsoid::Moon().b();
      node.Read("ellipsoid_a_m", &a);
      node.CheckRange("ellipsoid_a_m", a, 1.0e6, 3.0e6);
      node.Read("ellipsoid_b_m", &b);
      node.CheckRange("ellipsoid_b_m", b, 1.0e6, a);
      cfg->reference = ReferenceSurface::OfEllipsoid(a, b);
    }
  }
  std::string values = DemValueKindToString(cfg->values);
  node.Read("values", &values);
  try {
    cfg->values = StringToDemValueKind(values);
  } catch (const std::invalid_argument& e) {
    node.Fail("values", e.what());
  }
  node.Read("band", &cfg->band);
  node.CheckRange("band", cfg->band, 1, 1000);
}

namespace {

void RegisterGdal() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

// Silences GDAL's stderr handler for the scope and keeps the last message.
class QuietGdal {
 public:
  QuietGdal() {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietGdal() { CPLPopErrorHandler(); }
  QuietGdal(const QuietGdal&) = delete;
  QuietGdal& operator=(const QuietGdal&) = delete;
  static std::string Last() {
    const char* m = CPLGetLastErrorMsg();
    return (m && *m) ? std::string(": ") + m : std::string();
  }
};

struct DatasetCloser {
  void operator()(GDALDataset* ds) const { GDALClose(GDALDataset::ToHandle(ds)); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

// deg shifted by a multiple of 360 into (ref - 180, ref + 180] (not finite: unchanged).
double UnwrapNear(double deg, double ref_deg) {
  const double d = deg - ref_deg;
  if (!std::isfinite(d) || std::abs(d) <= 180.0) return deg;
  return ref_deg + std::remainder(d, 360.0);
}

std::string FormatDeg(double deg) { return fmt::format("{:.6g}", deg); }

}  // namespace

static DemProduct ReadDemUnguarded(const DemConfig& cfg) {
  const std::filesystem::path& path = cfg.path;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw DataError(path, "DEM file not found");
  RegisterGdal();
  QuietGdal quiet;
  DatasetPtr ds(GDALDataset::Open(path.string().c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  if (!ds) throw DataError(path, "GDAL cannot open it as a raster" + QuietGdal::Last());
  const int cols = ds->GetRasterXSize(), rows = ds->GetRasterYSize();
  if (cols < 2 || rows < 2) throw DataError(path, "raster is smaller than 2 x 2");
  // The posts are held as float32 (plus one row of float64 while reading).
  const std::string too_big =
      CheckMemoryBudget(4.0 * static_cast<double>(cols) * rows + 8.0 * cols,
                        std::to_string(cols) + " x " + std::to_string(rows) + " posts of float32");
  if (!too_big.empty()) throw DataError(path, "the raster " + too_big);
  if (cfg.band < 1 || cfg.band > ds->GetRasterCount()) {
    throw DataError(path, "has no band " + std::to_string(cfg.band));
  }
  GDALRasterBand* band = ds->GetRasterBand(cfg.band);
  {
    // GDAL reads a whole block to give one row; a pixel-interleaved file
    // holds every band in each block (a GeoTIFF may declare thousands).
    int bx = 0, by = 0;
    band->GetBlockSize(&bx, &by);
    const char* il = ds->GetMetadataItem("INTERLEAVE", "IMAGE_STRUCTURE");
    const double bands = (il && std::string(il) == "PIXEL") ? ds->GetRasterCount() : 1.0;
    const double block_bytes = static_cast<double>(std::max(bx, 1)) * std::max(by, 1) *
                               GDALGetDataTypeSizeBytes(band->GetRasterDataType()) * bands;
    const std::string too_big = CheckMemoryBudget(
        block_bytes, std::to_string(bx) + " x " + std::to_string(by) + " blocks of " +
                         std::to_string(static_cast<long>(bands)) + " band(s)");
    if (!too_big.empty()) throw DataError(path, "reading the raster " + too_big);
  }
  double gt[6];
  if (ds->GetGeoTransform(gt) != CE_None) throw DataError(path, "has no georeferencing");
  if (gt[2] != 0.0 || gt[4] != 0.0) throw DataError(path, "rotated grids are not supported");

  DemProduct out;
  out.driver = ds->GetDriver() ? ds->GetDriver()->GetDescription() : "";

  // Pixel centre (col, row) -> (lon, lat) in degrees.
  const OGRSpatialReference* srs = ds->GetSpatialRef();
  std::unique_ptr<OGRSpatialReference> geog;
  std::unique_ptr<OGRCoordinateTransformation> ct;
  double to_deg = 1.0;
  ReferenceSurface product_ref = ReferenceSurface::None();
  bool have_srs = srs != nullptr && !srs->IsEmpty();
  if (have_srs) {
    OGRErr err = OGRERR_NONE;
    const double a = srs->GetSemiMajor(&err);
    const double b = srs->GetSemiMinor(&err);
    if (err != OGRERR_NONE || !(a > 0) || !(b > 0)) {
      throw DataError(path, "its coordinate system has no usable ellipsoid");
    }
    if (std::abs(a - b) < 1e-3) {
      product_ref = ReferenceSurface::Sphere(a);
    } else {
      product_ref = ReferenceSurface::OfEllipsoid(a, b);
      if (product_ref.IsSimulationEllipsoid()) product_ref = ReferenceSurface::None();
    }
    if (srs->IsGeographic()) {
      to_deg = srs->GetAngularUnits() * kRadToDeg;
    } else if (srs->IsProjected()) {
      geog.reset(srs->CloneGeogCS());
      OGRSpatialReference src(*srs);
      src.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
      geog->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
      ct.reset(OGRCreateCoordinateTransformation(&src, geog.get()));
      if (!ct)
        throw DataError(path, "cannot convert its projection to lat/lon" + QuietGdal::Last());
      to_deg = geog->GetAngularUnits() * kRadToDeg;
    } else {
      throw DataError(path, "its coordinate system is neither geographic nor projected");
    }
  }
  auto lonlat = [&](double col, double row, double* lon, double* lat) {
    double x = gt[0] + (col + 0.5) * gt[1];
    double y = gt[3] + (row + 0.5) * gt[5];
    if (ct && !ct->Transform(1, &x, &y)) {
      throw DataError(path, "cannot convert pixel coordinates to lat/lon" + QuietGdal::Last());
    }
    *lon = x * to_deg;
    *lat = y * to_deg;
  };
  double lon0, lat0, lon1, lat1, lonr, latr;
  lonlat(0, 0, &lon0, &lat0);
  lonlat(1, 0, &lon1, &lat1);
  lonlat(0, 1, &lonr, &latr);
  const double dlon = UnwrapNear(lon1, lon0) - lon0;
  const double dlat = latr - lat0;
  if (!have_srs && (std::abs(lat0) > 90.5 || std::abs(lon0) > 720.0)) {
    throw DataError(path, "has no coordinate system and its geotransform is not in degrees");
  }
  if (!(std::abs(dlon) > 0) || !(std::abs(dlat) > 0) || std::abs(lat1 - lat0) > 1e-9 ||
      std::abs(UnwrapNear(lonr, lon0) - lon0) > 1e-9) {
    throw DataError(path,
                    "is not on a regular lat/lon grid (only geographic and equirectangular "
                    "grids are supported)");
  }
  // The middle and the far corner must land on the linear grid.
  for (const auto& [c, r] : {std::pair<double, double>{0.5 * (cols - 1), 0.5 * (rows - 1)},
                             std::pair<double, double>{cols - 1.0, rows - 1.0}}) {
    double lon, lat;
    lonlat(c, r, &lon, &lat);
    const double elon = lon0 + c * dlon, elat = lat0 + r * dlat;
    if (std::abs(UnwrapNear(lon, elon) - elon) > 1e-6 * std::abs(dlon) * cols + 1e-9 ||
        std::abs(lat - elat) > 1e-6 * std::abs(dlat) * rows + 1e-9) {
      throw DataError(path,
                      "is not on a regular lat/lon grid (only geographic and "
                      "equirectangular grids are supported)");
    }
  }

  // The posts must lie on the sphere: latitudes within [-90, 90] deg and at
  // most one turn of longitude (pixel centres, half a post of slack).
  const double lat_last = lat0 + (rows - 1.0) * dlat;
  const double lat_slack = 90.0 + 0.5 * std::abs(dlat) + 1e-6;
  if (!(std::abs(lat0) <= lat_slack) || !(std::abs(lat_last) <= lat_slack)) {
    throw DataError(path, "its rows span latitudes " + FormatDeg(lat0) + " to " +
                              FormatDeg(lat_last) + " deg, outside [-90, 90]");
  }
  if (!(cols * std::abs(dlon) <= 360.0 + std::abs(dlon) + 1e-6)) {
    throw DataError(path, "its " + std::to_string(cols) + " columns of " +
                              FormatDeg(std::abs(dlon)) +
                              " deg span more than 360 deg of longitude");
  }

  // Values.
  int has = 0;
  double nodata = band->GetNoDataValue(&has);
  const bool has_nodata = has != 0;
  double scale = band->GetScale(&has);
  if (!has || scale == 0.0) scale = 1.0;
  double offset = band->GetOffset(&has);
  if (!has) offset = 0.0;
  out.scale = scale;
  out.offset = offset;

  const bool flip_cols = dlon < 0;
  double adlon = std::abs(dlon);
  double west = (flip_cols ? lon0 + (cols - 1) * dlon : lon0) - 0.5 * adlon;  // west edge
  double north_or_first_edge = lat0 - 0.5 * dlat;
  double adlat = dlat;
  // Products whose projected pixel size is rounded (LDEM_4's label: MAP_SCALE
  // 7580.84 m for 0.25 deg = 7580.80 m) drift from their nominal grid by a few
  // ppm; a grid within 2e-5 of spanning 360 (180) deg is snapped to it, with
  // its edges on multiples of half a post.
  if (std::abs(cols * adlon - 360.0) < 2e-5 * 360.0) {
    adlon = 360.0 / cols;
    west = std::round(west / (0.5 * adlon)) * (0.5 * adlon);
  }
  if (std::abs(rows * std::abs(dlat) - 180.0) < 2e-5 * 180.0) {
    adlat = (dlat < 0 ? -180.0 : 180.0) / rows;
    north_or_first_edge = dlat < 0 ? 90.0 : -90.0;
  }
  GeoGrid g;
  g.rows = rows;
  g.cols = cols;
  g.dlon_rad = adlon * kDegToRad;
  g.lon0_rad = (west + 0.5 * adlon) * kDegToRad;
  g.lat0_rad = (north_or_first_edge + 0.5 * adlat) * kDegToRad;
  g.dlat_rad = adlat * kDegToRad;
  GeoRaster raster(g);
  std::vector<double> line(static_cast<size_t>(cols));
  for (int r = 0; r < rows; ++r) {
    if (band->RasterIO(GF_Read, 0, r, cols, 1, line.data(), cols, 1, GDT_Float64, 0, 0) !=
        CE_None) {
      throw DataError(path, "read error at row " + std::to_string(r) +
                                " (a truncated or corrupt file?)" + QuietGdal::Last());
    }
    for (int c = 0; c < cols; ++c) {
      const double dn = line[c];
      const bool hole = std::isnan(dn) || (has_nodata && (dn == nodata));
      line[c] = hole ? std::numeric_limits<double>::quiet_NaN() : dn * scale + offset;
    }
    // Store value - offset (= DN * scale, exact in float for integer DN); the
    // offset and any reference radius are applied below in double.
    for (int c = 0; c < cols; ++c) {
      raster.at(r, flip_cols ? cols - 1 - c : c) = static_cast<float>(line[c] - offset);
    }
  }

  // Heights or radii?
  bool radius = cfg.values == DemValueKind::kRadius;
  if (cfg.values == DemValueKind::kAuto) {
    radius = std::abs(offset) > 1.0e6;
    if (!radius) {
      std::vector<float> sample;
      const auto& d = raster.data();
      const size_t step = std::max<size_t>(1, d.size() / 10000);
      for (size_t i = 0; i < d.size(); i += step) {
        if (std::isfinite(d[i])) sample.push_back(d[i]);
      }
      if (!sample.empty()) {
        std::nth_element(sample.begin(), sample.begin() + sample.size() / 2, sample.end());
        radius = sample[sample.size() / 2] + offset > 1.0e6;
      }
    }
  }

  ReferenceSurface ref = cfg.reference_auto ? product_ref : cfg.reference;
  if (cfg.reference_auto && !have_srs) {
    spdlog::warn("DEM {}: no coordinate system; heights taken as above the simulation ellipsoid",
                 path.string());
  }
  // Shift stored (value - offset) to heights: h = value - R_ref for radii, value otherwise.
  double shift = offset;
  if (radius) {
    // A radius at planetocentric latitude is exactly a height above any sphere;
    // use the explicit sphere, else the product's semi-major axis, else LOLA's.
    double R = MoonConstants::kLolaSphereRadius_m;
    if (ref.kind == ReferenceSurface::Kind::kSphere ||
        ref.kind == ReferenceSurface::Kind::kEllipsoid) {
      R = ref.equatorial_radius_m;
    } else if (have_srs) {
      R = srs->GetSemiMajor();
    }
    ref = ReferenceSurface::Sphere(R);
    shift = offset - R;
  }
  if (shift != 0.0) {
    for (float& v : raster.mutable_data()) v = static_cast<float>(static_cast<double>(v) + shift);
  }
  raster.Update();
  out.values_were_radii = radius;
  out.reference = ref;
  out.no_data_count = raster.CountNoData();
  if (out.no_data_count == static_cast<int64_t>(rows) * cols) {
    throw DataError(path, "every post is no-data (" + std::to_string(cols) + " x " +
                              std::to_string(rows) + "): no heights to use");
  }
  out.raster = std::move(raster);
  spdlog::info("DEM {}: {} x {} posts ({}), {}, reference {}, {} no-data cells", path.string(),
               cols, rows, out.driver, radius ? "radii" : "heights", ref.ToString(),
               out.no_data_count);
  if (out.no_data_count > 0) {
    spdlog::warn("DEM {}: {} no-data cells (holes); queries on them return NaN", path.string(),
                 out.no_data_count);
  }
  return out;
}

DemProduct ReadDem(const DemConfig& cfg) {
  // GDAL's drivers (and PROJ below them) may throw; a file that makes them
  // is bad input like any other.
  try {
    return ReadDemUnguarded(cfg);
  } catch (const DataError&) {
    throw;
  } catch (const ConfigError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw DataError(cfg.path, "ran out of memory while GDAL read it");
  } catch (const std::exception& e) {
    throw DataError(cfg.path, std::string("GDAL failed to read it: ") + e.what());
  }
}

std::unique_ptr<RasterTerrain> LoadDem(const DemConfig& cfg) {
  DemProduct p = ReadDem(cfg);
  const std::string desc =
      "DEM " + cfg.path.filename().string() + " (" + p.driver + ", " + p.reference.ToString() + ")";
  return std::make_unique<RasterTerrain>(std::move(p.raster), p.reference, cfg.interpolation, desc);
}

std::unique_ptr<RasterTerrain> LoadDem(const std::filesystem::path& path, Interpolation interp) {
  DemConfig cfg;
  cfg.path = path;
  cfg.interpolation = interp;
  return LoadDem(cfg);
}

void WriteDem(const GeoRaster& raster, const std::filesystem::path& path,
              const DemWriteOptions& options) {
  RegisterGdal();
  QuietGdal quiet;
  // Only GeoTIFF can state heights above an ellipsoid at geodetic latitude;
  // ISIS3 cubes declare planetocentric latitude (GDAL reads them as a sphere).
  if (options.format != "GTiff") {
    throw DataError(path, "can only write GTiff DEMs, not '" + options.format + "'");
  }
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName(options.format.c_str());
  if (!driver) throw DataError(path, "GDAL has no driver '" + options.format + "'");
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  const std::filesystem::path partial = path.string() + ".partial";
  std::filesystem::remove(partial, ec);
  const GeoGrid& g = raster.grid();
  char** opts = nullptr;
  if (options.format == "GTiff") {
    opts = CSLSetNameValue(opts, "TILED", "YES");
    opts = CSLSetNameValue(opts, "COMPRESS", "DEFLATE");
    opts = CSLSetNameValue(opts, "PREDICTOR", "3");
    if (static_cast<double>(g.rows) * g.cols * 4 > 3.5e9) {
      opts = CSLSetNameValue(opts, "BIGTIFF", "YES");
    }
  }
  {
    DatasetPtr ds(driver->Create(partial.string().c_str(), g.cols, g.rows, 1, GDT_Float32, opts));
    CSLDestroy(opts);
    if (!ds) throw DataError(path, "cannot create the file" + QuietGdal::Last());
    // North-up: flip rows when the raster runs south to north.
    const bool flip = g.dlat_rad > 0;
    const double lat_first = flip ? g.lat_of_row(g.rows - 1) : g.lat0_rad;
    const double adlat = std::abs(g.dlat_rad);
    double gt[6] = {(g.lon0_rad - 0.5 * g.dlon_rad) * kRadToDeg,
                    g.dlon_rad * kRadToDeg,
                    0.0,
                    (lat_first + 0.5 * adlat) * kRadToDeg,
                    0.0,
                    -adlat * kRadToDeg};
    ds->SetGeoTransform(gt);
    const Ellipsoid& e = Ellipsoid::Moon();
    OGRSpatialReference srs;
    srs.SetGeogCS("Moon (trnsim ellipsoid)", "Moon_trnsim", "Moon_trnsim_ellipsoid", e.a(),
                  e.a() / (e.a() - e.b()), "Reference_Meridian", 0.0);
    ds->SetSpatialRef(&srs);
    ds->SetMetadataItem("TRNSIM_REFERENCE",
                        "ellipsoid a=1738540 m b=1738000 m (heights along "
                        "the normal, geodetic latitude)");
    for (const auto& [k, v] : options.metadata) ds->SetMetadataItem(k.c_str(), v.c_str());
    GDALRasterBand* band = ds->GetRasterBand(1);
    band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
    band->SetUnitType("m");
    std::vector<float> line(static_cast<size_t>(g.cols));
    for (int r = 0; r < g.rows; ++r) {
      const int src = flip ? g.rows - 1 - r : r;
      std::copy_n(&raster.data()[static_cast<size_t>(src) * g.cols], g.cols, line.begin());
      if (band->RasterIO(GF_Write, 0, r, g.cols, 1, line.data(), g.cols, 1, GDT_Float32, 0, 0) !=
          CE_None) {
        throw DataError(path, "write error" + QuietGdal::Last());
      }
    }
    ds->FlushCache();
    if (CPLGetLastErrorType() == CE_Failure) {
      throw DataError(path, "write error" + QuietGdal::Last());
    }
  }
  if (CPLGetLastErrorType() == CE_Failure) throw DataError(path, "write error" + QuietGdal::Last());
  CommitFile(partial, path);
}

}  // namespace trnsim
