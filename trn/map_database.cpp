// The TRN map database (see trn/map_database.h).

#include "trn/map_database.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "core/output.h"
#include "env/dem.h"
#include "env/sun.h"
#include "render/image_io.h"

namespace trnsim::trn {

void MapConfig::Validate() const {
  auto fail = [](const char* key, const std::string& msg) { throw ConfigError("", 0, key, msg); };
  if (!(std::abs(center_lat_rad) < 89.0 * kDegToRad)) fail("center", "latitude within +-89 deg");
  if (!std::isfinite(center_lon_rad)) fail("center", "longitude must be finite");
  if (!(size_east_m > 0 && size_north_m > 0)) fail("size-m", "sizes must be > 0");
  if (!(gsd_m > 0)) fail("gsd-m", "must be > 0");
  if (size_east_m / gsd_m < 16 || size_north_m / gsd_m < 16)
    fail("size-m", "the map must be at least 16 x 16 pixels");
  if (size_east_m / gsd_m > 20000 || size_north_m / gsd_m > 20000)
    fail("size-m", "the map must be at most 20000 x 20000 pixels");
  if (!(sun_elevation_rad > 0 && sun_elevation_rad <= kPi / 2))
    fail("sun-el", "must be in (0, 90] deg (a map needs the sun up)");
  if (!std::isfinite(sun_azimuth_rad)) fail("sun-az", "must be finite");
  photometry.Validate();
}

MapDatabase::MapDatabase(MapConfig config, GeoRaster ortho, GeoRaster dem, std::string source)
    : config_(std::move(config)),
      ortho_(std::move(ortho)),
      dem_(std::move(dem)),
      source_(std::move(source)) {
  TRNSIM_DEMAND(ortho_.rows() == dem_.rows() && ortho_.cols() == dem_.cols());
}

GrayImage MapDatabase::CalcMapImage() const {
  GrayImage g;
  g.width = ortho_.cols();
  g.height = ortho_.rows();
  g.pixels = ortho_.data();
  return g;
}

Geodetic MapDatabase::CalcGeodetic(double x_px, double y_px) const {
  Geodetic g;
  g.lat_rad = grid().lat_of_row(y_px);
  g.lon_rad = grid().lon_of_col(x_px);
  g.alt_m = dem_.Sample(g.lat_rad, g.lon_rad, Interpolation::kBilinear);
  return g;
}

Eigen::Vector3d MapDatabase::CalcPointM(double x_px, double y_px) const {
  const Geodetic g = CalcGeodetic(x_px, y_px);
  if (!std::isfinite(g.alt_m)) return Eigen::Vector3d::Constant(std::nan(""));
  return Ellipsoid::Moon().CalcCartesian(g);
}

Eigen::Vector2d MapDatabase::CalcPixel(double lat_rad, double lon_rad) const {
  const GeoGrid& gr = grid();
  return {WrapLongitude(lon_rad - gr.lon0_rad) / gr.dlon_rad,
          (lat_rad - gr.lat0_rad) / gr.dlat_rad};
}

Eigen::Vector2d MapDatabase::CalcPixelOfPoint(const Eigen::Vector3d& p_MQ_M) const {
  const Geodetic g = Ellipsoid::Moon().CalcGeodetic(p_MQ_M);
  return CalcPixel(g.lat_rad, g.lon_rad);
}

MapDatabase RenderMapDatabase(const TerrainSource& terrain, const MapConfig& config) {
  config.Validate();
  const Ellipsoid& E = Ellipsoid::Moon();
  const GeoGrid grid = MakeLocalGrid(config.center_lat_rad, config.center_lon_rad,
                                     config.size_east_m, config.size_north_m, config.gsd_m, E);
  // The map's heights at its own posts' level of detail (what an orbital
  // DEM at the map's GSD holds).
  GeoRaster dem = SampleTerrain(terrain, grid, config.gsd_m);
  const int64_t holes = dem.CountNoData();
  if (holes > 0) {
    throw DataError(terrain.description(),
                    fmt::format("the terrain does not cover the map ({} of {} posts without data)",
                                holes, int64_t(grid.rows) * grid.cols));
  }
  const LandingFrame L(config.center_lat_rad, config.center_lon_rad);
  const Eigen::Vector3d to_sun_M =
      CalcSunDirectionFromAzEl(L, config.sun_azimuth_rad, config.sun_elevation_rad);
  // Cell sizes [m] at the centre (row spacing de along east, dn along north).
  const double s = std::sin(config.center_lat_rad);
  const double w = 1.0 - E.e2() * s * s;
  const double Rn = E.a() / std::sqrt(w), Rm = E.a() * (1.0 - E.e2()) / (w * std::sqrt(w));
  const double de = grid.dlon_rad * Rn * std::cos(config.center_lat_rad);
  const double dn = std::abs(grid.dlat_rad) * Rm;
  const double R = std::sqrt(Rn * Rm);
  const int rows = grid.rows, cols = grid.cols;
  auto H = [&](int r, int c) {
    return static_cast<double>(dem.at(std::clamp(r, 0, rows - 1), std::clamp(c, 0, cols - 1)));
  };
  auto Hb = [&](double r, double c) {  // bilinear, clamped
    r = std::clamp(r, 0.0, rows - 1.0);
    c = std::clamp(c, 0.0, cols - 1.0);
    const int r0 = std::min(int(r), rows - 2), c0 = std::min(int(c), cols - 2);
    const double fr = r - r0, fc = c - c0;
    return (1 - fr) * ((1 - fc) * H(r0, c0) + fc * H(r0, c0 + 1)) +
           fr * ((1 - fc) * H(r0 + 1, c0) + fc * H(r0 + 1, c0 + 1));
  };
  float hmax = -std::numeric_limits<float>::infinity();
  for (float v : dem.data()) hmax = std::max(hmax, v);
  // Sun ray toward the sun per map step of one cell (east, north), in cells.
  const double se = std::sin(config.sun_azimuth_rad), sn = std::cos(config.sun_azimuth_rad);
  const double step_m = std::min(de, dn);
  const double dc = se * step_m / de, dr = -sn * step_m / dn;
  const double tan_el = std::tan(config.sun_elevation_rad);
  GeoRaster ortho(grid, 0.0f);
  const Eigen::Vector3d up(0, 0, 1);
  for (int r = 0; r < rows; ++r) {
    const double lat = grid.lat_of_row(r);
    for (int c = 0; c < cols; ++c) {
      const double lon = grid.lon_of_col(c);
      const double dhde =
          (H(r, c + 1) - H(r, c - 1)) / ((std::min(c + 1, cols - 1) - std::max(c - 1, 0)) * de);
      const double dhdn =
          -(H(r + 1, c) - H(r - 1, c)) / ((std::min(r + 1, rows - 1) - std::max(r - 1, 0)) * dn);
      const Eigen::Vector3d n = Eigen::Vector3d(-dhde, -dhdn, 1.0).normalized();
      const Eigen::Vector3d to_sun = E.CalcRotationEnu(lat, lon).transpose() * to_sun_M;
      double vis = n.dot(to_sun) > 0 ? 1.0 : 0.0;
      if (config.shadows && vis > 0) {
        const double h0 = H(r, c);
        for (int k = 1;; ++k) {
          const double d = k * step_m;
          const double z = h0 + d * tan_el;
          if (z > hmax) break;
          const double rr = r + k * dr, cc = c + k * dc;
          if (rr < 0 || cc < 0 || rr > rows - 1 || cc > cols - 1) break;
          if (Hb(rr, cc) - d * d / (2 * R) > z) {
            vis = 0.0;
            break;
          }
        }
      }
      ortho.at(r, c) = static_cast<float>(
          CalcRadianceFactor(config.photometry, config.photometry.albedo, n, to_sun, up, vis));
    }
  }
  ortho.Update();
  return MapDatabase(config, std::move(ortho), std::move(dem), terrain.description());
}

namespace {

nlohmann::json GridJson(const GeoGrid& g) {
  return {{"rows", g.rows},
          {"cols", g.cols},
          {"lat0_deg", g.lat0_rad * kRadToDeg},
          {"lon0_deg", g.lon0_rad * kRadToDeg},
          {"dlat_deg", g.dlat_rad * kRadToDeg},
          {"dlon_deg", g.dlon_rad * kRadToDeg}};
}

}  // namespace

void WriteMapDatabase(const MapDatabase& map, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const MapConfig& c = map.config();
  DemWriteOptions o;
  o.metadata["TRNSIM_CONTENT"] = "radiance factor I/F (orthoimage)";
  o.metadata["TRNSIM_SOURCE"] = map.source();
  WriteDem(map.ortho(), dir / "ortho.tif", o);
  DemWriteOptions od;
  od.metadata["TRNSIM_CONTENT"] = "height above the ellipsoid [m]";
  od.metadata["TRNSIM_SOURCE"] = map.source();
  WriteDem(map.dem(), dir / "dem.tif", od);
  // 8-bit image of the orthoimage: I/F scaled so that the 99.9th percentile is 250.
  std::vector<float> v = map.ortho().data();
  const size_t k = static_cast<size_t>(0.999 * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  const double top = std::max(1e-9, double(v[k]));
  Image<uint16_t> png;
  png.width = map.ortho().cols();
  png.height = map.ortho().rows();
  png.pixels.resize(map.ortho().data().size());
  for (size_t i = 0; i < png.pixels.size(); ++i) {
    png.pixels[i] = static_cast<uint16_t>(
        std::clamp(std::lround(map.ortho().data()[i] / top * 250.0), 0L, 255L));
  }
  WriteGrayImage(dir / "ortho.png", png, 8);
  nlohmann::json j;
  j["format"] = "trnsim TRN map database 1";
  j["grid"] = GridJson(map.grid());
  j["frame"] = {{"description",
                 "geodetic lat/lon grid on the simulation ellipsoid, pixel (x, y) = (column, row), "
                 "row 0 north; heights above the ellipsoid"},
                {"center_lat_deg", c.center_lat_rad * kRadToDeg},
                {"center_lon_deg", c.center_lon_rad * kRadToDeg}};
  j["size_m"] = {c.size_east_m, c.size_north_m};
  j["gsd_m"] = c.gsd_m;
  j["sun"] = {{"azimuth_deg", c.sun_azimuth_rad * kRadToDeg},
              {"elevation_deg", c.sun_elevation_rad * kRadToDeg},
              {"shadows", c.shadows}};
  j["photometry"] = {{"model", PhotometricModelToString(c.photometry.model)},
                     {"albedo", c.photometry.albedo},
                     {"ambient", c.photometry.ambient}};
  j["source"] = map.source();
  j["files"] = {{"ortho", "ortho.tif"}, {"image", "ortho.png"}, {"dem", "dem.tif"}};
  j["image_scale"] = {{"if_per_dn", top / 250.0}};
  WriteFileAtomically(dir / "map.json", j.dump(2) + "\n");
}

MapDatabase ReadMapDatabase(const std::filesystem::path& dir) {
  const auto json_path = dir / "map.json";
  if (!PathExists(json_path)) throw DataError(json_path, "no map.json (not a MAPDIR)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadTextFile(json_path));
  } catch (const nlohmann::json::exception& e) {
    throw DataError(json_path, std::string("malformed JSON: ") + e.what());
  }
  MapConfig c;
  try {
    c.center_lat_rad = j.at("frame").at("center_lat_deg").get<double>() * kDegToRad;
    c.center_lon_rad = j.at("frame").at("center_lon_deg").get<double>() * kDegToRad;
    c.size_east_m = j.at("size_m").at(0).get<double>();
    c.size_north_m = j.at("size_m").at(1).get<double>();
    c.gsd_m = j.at("gsd_m").get<double>();
    c.sun_azimuth_rad = j.at("sun").at("azimuth_deg").get<double>() * kDegToRad;
    c.sun_elevation_rad = j.at("sun").at("elevation_deg").get<double>() * kDegToRad;
    c.shadows = j.at("sun").at("shadows").get<bool>();
    c.photometry.model =
        StringToPhotometricModel(j.at("photometry").at("model").get<std::string>());
    c.photometry.albedo = j.at("photometry").at("albedo").get<double>();
    c.photometry.ambient = j.at("photometry").at("ambient").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw DataError(json_path, std::string("missing or malformed key: ") + e.what());
  }
  try {
    c.Validate();
  } catch (const ConfigError& e) {
    throw DataError(json_path, fmt::format("{}: {}", e.key(), e.message()));
  }
  // The grid both rasters must lie on, with the map centre on it.
  GeoGrid want;
  try {
    const nlohmann::json& g = j.at("grid");
    want.rows = g.at("rows").get<int>();
    want.cols = g.at("cols").get<int>();
    want.lat0_rad = g.at("lat0_deg").get<double>() * kDegToRad;
    want.lon0_rad = g.at("lon0_deg").get<double>() * kDegToRad;
    want.dlat_rad = g.at("dlat_deg").get<double>() * kDegToRad;
    want.dlon_rad = g.at("dlon_deg").get<double>() * kDegToRad;
  } catch (const nlohmann::json::exception& e) {
    throw DataError(json_path, std::string("missing or malformed key: ") + e.what());
  }
  const Eigen::Vector2d centre_px(
      std::remainder(c.center_lon_rad - want.lon0_rad, 2 * kPi) / want.dlon_rad,
      (c.center_lat_rad - want.lat0_rad) / want.dlat_rad);
  if (!(centre_px.x() >= -0.5 && centre_px.x() <= want.cols - 0.5 && centre_px.y() >= -0.5 &&
        centre_px.y() <= want.rows - 0.5)) {
    throw DataError(json_path,
                    "the map centre (frame.center_lat_deg, center_lon_deg) lies off "
                    "its grid");
  }
  DemConfig dc;
  dc.reference_auto = false;
  dc.reference = ReferenceSurface::None();
  dc.path = dir / "ortho.tif";
  GeoRaster ortho = ReadDem(dc).raster;
  dc.path = dir / "dem.tif";
  GeoRaster dem = ReadDem(dc).raster;
  // Both rasters on that grid (to a hundredth of a post).
  for (const auto& [name, r] :
       {std::pair<const char*, const GeoRaster*>{"ortho.tif", &ortho}, {"dem.tif", &dem}}) {
    const GeoGrid& g = r->grid();
    const double tol = 0.01 * std::abs(g.dlat_rad);
    if (g.rows != want.rows || g.cols != want.cols ||
        !(std::abs(g.lat0_rad - want.lat0_rad) <= tol) ||
        !(std::abs(std::remainder(g.lon0_rad - want.lon0_rad, 2 * kPi)) <= tol) ||
        !(std::abs(g.dlat_rad - want.dlat_rad) <= 1e-3 * std::abs(g.dlat_rad)) ||
        !(std::abs(g.dlon_rad - want.dlon_rad) <= 1e-3 * g.dlon_rad)) {
      throw DataError(dir / name, fmt::format("its grid ({} x {} posts) is not the one map.json "
                                              "gives ({} x {} posts)",
                                              g.cols, g.rows, want.cols, want.rows));
    }
  }
  return MapDatabase(c, std::move(ortho), std::move(dem), j.value("source", std::string()));
}

}  // namespace trnsim::trn
