// DEM rasters through GDAL: LDEM_4 (PDS3) against its raw IMG values, GeoTIFF
// and ISIS3 round trips, scale/offset/no-data, and errors.
#include <gtest/gtest.h>

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>

#include "core/errors.h"
#include "core/output.h"
#include "env/dem.h"
#include "env/procedural.h"
#include "tests/env/terrain_properties.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

constexpr double kDeg = kDegToRad;

std::filesystem::path Ldem4() { return testing::SharedDataDir() / "moon" / "LDEM_4.LBL"; }

int16_t RawDn(int row, int col) {
  std::ifstream in(testing::SharedDataDir() / "moon" / "LDEM_4.IMG", std::ios::binary);
  in.seekg((static_cast<std::streamoff>(row) * 1440 + col) * 2);
  unsigned char b[2];
  in.read(reinterpret_cast<char*>(b), 2);
  return static_cast<int16_t>(b[0] | (b[1] << 8));  // LSB first
}

TEST(TerrainDem, Ldem4MatchesRawImgValues) {
  TRNSIM_REQUIRE_SHARED_DATA("LDEM_4.IMG");
  DemConfig cfg;
  cfg.path = Ldem4();
  const DemProduct p = ReadDem(cfg);
  EXPECT_EQ(p.driver, "PDS");
  EXPECT_EQ(p.raster.rows(), 720);
  EXPECT_EQ(p.raster.cols(), 1440);
  EXPECT_TRUE(p.values_were_radii);  // GDAL reports offset 1737400 m
  ASSERT_EQ(p.reference.kind, ReferenceSurface::Kind::kSphere);
  EXPECT_DOUBLE_EQ(p.reference.equatorial_radius_m, 1737400.0);
  EXPECT_EQ(p.no_data_count, 0);
  EXPECT_NEAR(p.raster.grid().lat0_rad, 89.875 * kDeg, 1e-12);
  EXPECT_NEAR(WrapLongitude(p.raster.grid().lon0_rad), 0.125 * kDeg, 1e-12);
  EXPECT_NEAR(p.raster.grid().dlat_rad, -0.25 * kDeg, 1e-14);
  EXPECT_TRUE(p.raster.bounds().global);

  const auto terrain = LoadDem(Ldem4());
  const Ellipsoid& e = Ellipsoid::Moon();
  double max_native_err = 0, max_ellipsoid_err = 0;
  for (const auto& [row, col] : std::vector<std::pair<int, int>>{{0, 0},
                                                                 {0, 1439},
                                                                 {100, 200},
                                                                 {359, 719},
                                                                 {360, 720},
                                                                 {500, 1000},
                                                                 {719, 1439},
                                                                 {250, 77}}) {
    const double h_native = RawDn(row, col) * 0.5;  // DN x 0.5 m above 1737.4 km
    EXPECT_EQ(p.raster.at(row, col), static_cast<float>(h_native)) << row << "," << col;
    const double latc = (89.875 - 0.25 * row) * kDeg, lon = (0.125 + 0.25 * col) * kDeg;
    max_native_err =
        std::max(max_native_err, std::abs(terrain->CalcNativeHeight(latc, lon) - h_native));
    // The DEM surface point and its geodetic altitude on the simulation ellipsoid.
    const double R = 1737400.0 + h_native;
    const Eigen::Vector3d p_M(R * std::cos(latc) * std::cos(lon),
                              R * std::cos(latc) * std::sin(lon), R * std::sin(latc));
    const Geodetic g = e.CalcGeodetic(p_M);
    max_ellipsoid_err =
        std::max(max_ellipsoid_err, std::abs(terrain->CalcHeight(g.lat_rad, g.lon_rad) - g.alt_m));
  }
  EXPECT_LT(max_native_err, 1e-6);
  EXPECT_LT(max_ellipsoid_err, 1e-3);  // iteration converged onto the pixel centre
  // At the equator the ellipsoid lies 1140 m above the 1737.4 km sphere.
  const double h0 = terrain->CalcNativeHeight(0.125 * kDeg, 0.125 * kDeg);
  EXPECT_NEAR(terrain->CalcHeight(0.125 * kDeg, 0.125 * kDeg), h0 - 1140.0, 5.0);
}

TEST(TerrainDem, Ldem4PolesWrapAndProperties) {
  TRNSIM_REQUIRE_SHARED_DATA("LDEM_4.IMG");
  for (Interpolation in : {Interpolation::kBilinear, Interpolation::kBicubic}) {
    const auto t = LoadDem(Ldem4(), in);
    EXPECT_EQ(t->interpolation(), in);
    const double n = t->CalcHeight(kPi / 2, 0.0);
    ASSERT_TRUE(std::isfinite(n));
    EXPECT_NEAR(t->CalcHeight(kPi / 2, 2.0), n, 1e-9);
    EXPECT_TRUE(std::isfinite(t->CalcHeight(-kPi / 2, 1.0)));
    EXPECT_TRUE(t->CalcNormalEnu(kPi / 2, 0.3).allFinite());
    EXPECT_NEAR(t->CalcHeight(0.3, -1e-9), t->CalcHeight(0.3, 2 * kPi - 1e-9), 1e-6);
    // LOLA heights span about -9 km .. +11 km above 1737.4 km; ellipsoid heights are lower.
    EXPECT_LT(std::abs(t->CalcHeight(0.2, 0.5)), 12000.0);
    EXPECT_TRUE(testing::CheckTerrainProperties(*t, 300));
  }
}

TEST(TerrainDem, MissingAndCorruptFilesNameThePath) {
  try {
    LoadDem("/nonexistent/dem.tif");
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dem.tif"), std::string::npos);
  }
  const auto dir = testing::MakeTempDir("corrupt");
  const auto bad = dir / "bad.tif";
  std::ofstream(bad) << "II*\x00 this is not a tiff";
  try {
    LoadDem(bad);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
  }
}

ProceduralTerrainConfig SmallSite() {
  ProceduralTerrainConfig c;
  c.site_lat_rad = -12.0 * kDeg;
  c.site_lon_rad = 175.0 * kDeg;
  c.size_east_m = 240;
  c.size_north_m = 160;
  c.resolution_m = 1.0;
  c.seed = 17;
  return c;
}

void ExpectSameRaster(const GeoRaster& a, const GeoRaster& b) {
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.cols(), b.cols());
  EXPECT_NEAR(a.grid().lat0_rad, b.grid().lat0_rad, 1e-13);
  EXPECT_NEAR(WrapLongitude(a.grid().lon0_rad - b.grid().lon0_rad), 0.0, 1e-13);
  // GeoTIFF keeps the geotransform to ~1e-14 deg: well below a micrometre over the grid.
  EXPECT_NEAR(a.grid().dlat_rad * a.rows(), b.grid().dlat_rad * b.rows(), 1e-13);
  EXPECT_NEAR(a.grid().dlon_rad * a.cols(), b.grid().dlon_rad * b.cols(), 1e-13);
  int differ = 0;
  for (size_t i = 0; i < a.data().size(); ++i) {
    const float x = a.data()[i], y = b.data()[i];
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) ++differ;
  }
  EXPECT_EQ(differ, 0);
}

TEST(TerrainDem, GeoTiffRoundTrip) {
  ProceduralTerrain t = GenerateProceduralTerrain(SmallSite());
  t.raster.at(10, 20) = std::numeric_limits<float>::quiet_NaN();
  t.raster.at(11, 21) = std::numeric_limits<float>::quiet_NaN();
  const auto dir = testing::MakeTempDir("geotiff");
  const auto path = dir / "site.tif";
  WriteDem(t.raster, path, {"GTiff", {{"TRNSIM_SEED", "17"}}});
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(dir / "site.tif.partial"));
  DemConfig cfg;
  cfg.path = path;
  const DemProduct p = ReadDem(cfg);
  EXPECT_EQ(p.driver, "GTiff");
  EXPECT_EQ(p.reference.kind, ReferenceSurface::Kind::kNone);  // the simulation's ellipsoid
  EXPECT_EQ(p.no_data_count, 2);
  ExpectSameRaster(t.raster, p.raster);
  const RasterTerrain mem(t.raster, ReferenceSurface::None(), Interpolation::kBilinear, "mem");
  const auto file = LoadDem(path);
  const GeoGrid& g = t.raster.grid();
  for (double v : {3.3, 50.5, 120.0}) {
    for (double u : {5.25, 100.0, 200.75}) {
      EXPECT_NEAR(file->CalcHeight(g.lat_of_row(v), g.lon_of_col(u)),
                  mem.CalcHeight(g.lat_of_row(v), g.lon_of_col(u)), 1e-6);
    }
  }
  EXPECT_TRUE(std::isnan(file->CalcHeight(g.lat_of_row(10.5), g.lon_of_col(20.5))));  // a hole
  // Writing the same raster twice gives the same bytes.
  WriteDem(t.raster, dir / "again.tif", {"GTiff", {{"TRNSIM_SEED", "17"}}});
  std::ifstream a(path, std::ios::binary), b(dir / "again.tif", std::ios::binary);
  const std::string sa((std::istreambuf_iterator<char>(a)), {}),
      sb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(sa, sb);
}

TEST(TerrainDem, ReadsIsis3Cubes) {
  // An ISIS3 cube as LOLA products come: heights above a 1737.4 km sphere at
  // planetocentric latitude, square 0.01 deg pixels, one hole.
  GDALAllRegister();
  const auto dir = testing::MakeTempDir("isis3");
  const auto path = dir / "region.cub";
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("ISIS3");
  ASSERT_NE(drv, nullptr);
  GDALDataset* ds = drv->Create(path.string().c_str(), 50, 30, 1, GDT_Float32, nullptr);
  ASSERT_NE(ds, nullptr);
  double gt[6] = {-40.0, 0.01, 0, 20.0, 0, -0.01};
  ds->SetGeoTransform(gt);
  OGRSpatialReference srs;
  srs.SetGeogCS("Moon", "D_Moon", "Moon", 1737400.0, 0.0, "Reference_Meridian", 0.0);
  ds->SetSpatialRef(&srs);
  GDALRasterBand* band = ds->GetRasterBand(1);
  std::vector<float> v(50 * 30);
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 50; ++j)
      v[i * 50 + j] = static_cast<float>(100.0 * std::sin(0.1 * i) - 3.5 * j);
  }
  v[7 * 50 + 9] = -3.4028226550889045e38f;  // ISIS3 NULL for 32-bit reals
  ASSERT_EQ(band->RasterIO(GF_Write, 0, 0, 50, 30, v.data(), 50, 30, GDT_Float32, 0, 0), CE_None);
  GDALClose(ds);

  DemConfig cfg;
  cfg.path = path;
  const DemProduct p = ReadDem(cfg);
  EXPECT_EQ(p.driver, "ISIS3");
  ASSERT_EQ(p.reference.kind, ReferenceSurface::Kind::kSphere) << p.reference.ToString();
  EXPECT_DOUBLE_EQ(p.reference.equatorial_radius_m, 1737400.0);
  EXPECT_EQ(p.no_data_count, 1);
  EXPECT_NEAR(p.raster.grid().lat0_rad, 19.995 * kDeg, 1e-12);
  EXPECT_NEAR(p.raster.grid().lon0_rad, -39.995 * kDeg, 1e-12);
  EXPECT_EQ(p.raster.at(3, 4), v[3 * 50 + 4]);
  EXPECT_TRUE(std::isnan(p.raster.at(7, 9)));
  // Converted like LDEM_4: at 19.9 deg the ellipsoid lies ~1.07 km above the sphere.
  const auto t = LoadDem(cfg);
  const double h_native = t->CalcNativeHeight(19.9 * kDeg, -39.8 * kDeg);
  EXPECT_NEAR(t->CalcHeight(19.9 * kDeg, -39.8 * kDeg), h_native - 1072.5, 5.0);
  EXPECT_THROW(WriteDem(p.raster, dir / "out.cub", {"ISIS3", {}}), DataError);
}

// A LOLA-like GeoTIFF written directly with GDAL: int16 DN, scale 0.5, offset
// 1737400 (radii), a 1737.4 km sphere, no-data -32768.
std::filesystem::path WriteScaledTiff(const std::filesystem::path& dir) {
  GDALAllRegister();
  const auto path = dir / "lola_like.tif";
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* ds = drv->Create(path.string().c_str(), 40, 20, 1, GDT_Int16, nullptr);
  double gt[6] = {10.0, 0.05, 0, 5.0, 0, -0.05};  // 0.05 deg posts from (4.975, 10.025)
  ds->SetGeoTransform(gt);
  OGRSpatialReference srs;
  srs.SetGeogCS("Moon 2000", "D_Moon_2000", "Moon_2000_IAU_IAG", 1737400.0, 0.0,
                "Reference_Meridian", 0.0);
  ds->SetSpatialRef(&srs);
  GDALRasterBand* band = ds->GetRasterBand(1);
  band->SetScale(0.5);
  band->SetOffset(1737400.0);
  band->SetNoDataValue(-32768);
  std::vector<int16_t> dn(40 * 20);
  for (int r = 0; r < 20; ++r) {
    for (int c = 0; c < 40; ++c) dn[r * 40 + c] = static_cast<int16_t>(100 * r - 37 * c);
  }
  dn[5 * 40 + 7] = -32768;
  if (band->RasterIO(GF_Write, 0, 0, 40, 20, dn.data(), 40, 20, GDT_Int16, 0, 0) != CE_None) {
    ADD_FAILURE() << "write failed";
  }
  GDALClose(ds);
  return path;
}

TEST(TerrainDem, HonoursScaleOffsetNoDataAndReference) {
  const auto dir = testing::MakeTempDir("scaled");
  const auto path = WriteScaledTiff(dir);
  DemConfig cfg;
  cfg.path = path;
  const DemProduct p = ReadDem(cfg);
  EXPECT_TRUE(p.values_were_radii);
  EXPECT_EQ(p.reference.kind, ReferenceSurface::Kind::kSphere);
  EXPECT_EQ(p.no_data_count, 1);
  EXPECT_EQ(p.raster.at(3, 4), static_cast<float>(0.5 * (300 - 37 * 4)));
  EXPECT_TRUE(std::isnan(p.raster.at(5, 7)));
  const auto t = LoadDem(cfg);
  const double latc = (4.975 - 0.05 * 5) * kDeg, lon = (10.025 + 0.05 * 7) * kDeg;
  EXPECT_TRUE(std::isnan(t->CalcNativeHeight(latc, lon)));
  // Explicit settings override the product: heights above the simulation ellipsoid.
  cfg.reference_auto = false;
  cfg.reference = ReferenceSurface::None();
  cfg.values = DemValueKind::kHeight;
  const DemProduct q = ReadDem(cfg);
  EXPECT_FALSE(q.values_were_radii);
  EXPECT_EQ(q.reference.kind, ReferenceSurface::Kind::kNone);
  EXPECT_NEAR(q.raster.at(3, 4), 1737400.0 + 0.5 * (300 - 37 * 4), 0.2);  // float of a radius
}

}  // namespace
}  // namespace trnsim

namespace trnsim {
namespace {

// A VRT raster (GDAL's XML, no pixel data: every post reads 0) on the Moon's sphere.
std::string Vrt(long cols, long rows, const std::string& geotransform,
                const std::string& band_extra = "") {
  return "<VRTDataset rasterXSize=\"" + std::to_string(cols) + "\" rasterYSize=\"" +
         std::to_string(rows) +
         "\">\n  <SRS>GEOGCS[&quot;Moon&quot;,DATUM[&quot;Moon&quot;,SPHEROID[&quot;Moon&quot;,"
         "1737400,0]],PRIMEM[&quot;Reference_Meridian&quot;,0],UNIT[&quot;degree&quot;,"
         "0.0174532925199433]]</SRS>\n  <GeoTransform>" +
         geotransform + "</GeoTransform>\n  <VRTRasterBand dataType=\"Float32\" band=\"1\">" +
         band_extra + "</VRTRasterBand>\n</VRTDataset>\n";
}

DemConfig DemAt(const std::filesystem::path& path) {
  DemConfig cfg;
  cfg.path = path;
  return cfg;
}

std::string DemError(const std::filesystem::path& path) {
  try {
    (void)ReadDem(DemAt(path));
  } catch (const DataError& e) {
    return e.what();
  }
  return "no error";
}

// Inputs found by fuzzing and the limits: DataErrors, never a hang or an OOM kill.
TEST(TerrainDem, HugeAllNoDataAndWildGeotransformsAreRefused) {
  const auto dir = testing::MakeTempDir("dem_limits");
  WriteFileAtomically(dir / "huge.vrt", Vrt(1000000, 1000000, "0, 0.00036, 0, 90, 0, -0.00018"));
  const std::string huge = DemError(dir / "huge.vrt");
  EXPECT_NE(huge.find("needs 3.6 TiB of memory (1000000 x 1000000 posts of float32)"),
            std::string::npos)
      << huge;
  WriteFileAtomically(dir / "holes.vrt",
                      Vrt(4, 4, "0, 1, 0, 2, 0, -1", "<NoDataValue>0</NoDataValue>"));
  EXPECT_NE(DemError(dir / "holes.vrt").find("every post is no-data"), std::string::npos);
  // A longitude of 1e300 once made the unwrapping loop forever.
  WriteFileAtomically(dir / "far.vrt", Vrt(4, 4, "1e300, 1, 0, 2, 0, -1"));
  EXPECT_NE(DemError(dir / "far.vrt"), "no error");
  // Found by fuzz_dem: an 8 x 8 GeoTIFF of 15000 pixel-interleaved bands made
  // GDAL allocate a 4 GiB block to give one row of band 1.
  ASSERT_EQ(setenv("TRNSIM_MEMORY_LIMIT_MB", "256", 1), 0);
  const std::string bands =
      DemError(testing::SourceDir() / "fuzz/corpus/dem/regression_pixel_interleaved_bands.tif");
  ASSERT_EQ(unsetenv("TRNSIM_MEMORY_LIMIT_MB"), 0);
  EXPECT_NE(bands.find("reading the raster needs"), std::string::npos) << bands;
  WriteFileAtomically(dir / "ok.vrt", Vrt(4, 4, "0, 1, 0, 2, 0, -1"));
  EXPECT_EQ(ReadDem(DemAt(dir / "ok.vrt")).raster.grid().cols, 4);
}

}  // namespace
}  // namespace trnsim
