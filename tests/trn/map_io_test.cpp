// The map database and frame sidecar readers: a written MAPDIR reads back
// bit for bit, and each inconsistency is a DataError naming the file.

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/errors.h"
#include "core/output.h"
#include "env/geo_raster.h"
#include "tests/test_util.h"
#include "trn/map_database.h"
#include "trn/position_fix.h"

namespace trnsim::trn {
namespace {

namespace fs = std::filesystem;

MapDatabase SmallMap() {
  MapConfig c;
  c.center_lat_rad = 10.0 * kDegToRad;
  c.center_lon_rad = 20.0 * kDegToRad;
  c.size_east_m = c.size_north_m = 240.0;
  c.gsd_m = 12.0;
  const GeoGrid g = MakeLocalGrid(c.center_lat_rad, c.center_lon_rad, 240.0, 240.0, 12.0);
  GeoRaster ortho(g), dem(g);
  for (size_t i = 0; i < ortho.data().size(); ++i) {
    ortho.mutable_data()[i] = 0.05f + 0.001f * static_cast<float>(i % 17);
    dem.mutable_data()[i] = 3.0f * static_cast<float>(i % 5);
  }
  ortho.Update();
  dem.Update();
  return MapDatabase(c, std::move(ortho), std::move(dem), "test");
}

std::string ErrorOf(const fs::path& dir) {
  try {
    (void)ReadMapDatabase(dir);
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST(MapDatabaseIo, RoundTripsAndRejectsInconsistentFolders) {
  const fs::path dir = testing::MakeTempDir("map_io");
  const MapDatabase map = SmallMap();
  WriteMapDatabase(map, dir);
  const MapDatabase back = ReadMapDatabase(dir);
  EXPECT_EQ(back.grid().rows, map.grid().rows);
  EXPECT_EQ(back.ortho().data(), map.ortho().data());
  EXPECT_EQ(back.dem().data(), map.dem().data());
  EXPECT_NEAR(back.grid().lat0_rad, map.grid().lat0_rad, 1e-12);

  const std::string good = ReadTextFile(dir / "map.json");
  auto edit = [&](const std::function<void(nlohmann::json&)>& f) {
    nlohmann::json j = nlohmann::json::parse(good);
    f(j);
    WriteFileAtomically(dir / "map.json", j.dump());
    return ErrorOf(dir);
  };
  EXPECT_NE(edit([](nlohmann::json& j) { j["gsd_m"] = 0; }).find("gsd-m: must be > 0"),
            std::string::npos);
  EXPECT_NE(edit([](nlohmann::json& j) { j["sun"]["elevation_deg"] = -5; }).find("sun-el"),
            std::string::npos);
  EXPECT_NE(edit([](nlohmann::json& j) {
              j["grid"]["rows"] = 21;
            }).find("ortho.tif: its grid (20 x 20 posts) is not the one map.json gives"),
            std::string::npos);
  EXPECT_NE(
      edit([](nlohmann::json& j) { j["frame"]["center_lat_deg"] = 11.0; }).find("off its grid"),
      std::string::npos);
  EXPECT_NE(edit([](nlohmann::json& j) { j.erase("grid"); }).find("missing or malformed key"),
            std::string::npos);
  WriteFileAtomically(dir / "map.json", good);
  EXPECT_EQ(ErrorOf(dir), "");
}

TEST(FrameSidecarIo, RejectsPosesAndIntrinsicsThatAreNotACamera) {
  const fs::path dir = testing::MakeTempDir("sidecar_io");
  const nlohmann::json good = {
      {"t_s", 12.5},
      {"X_MC", {{"R", {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}}}, {"p_m", {1738000, 0, 0}}}},
      {"intrinsics",
       {{"width", 64}, {"height", 48}, {"fx", 60}, {"fy", 60}, {"cx", 32}, {"cy", 24}}},
      {"landing_frame", {{"lat_deg", 1.0}, {"lon_deg", 2.0}}}};
  auto error_of = [&](const std::function<void(nlohmann::json&)>& f) {
    nlohmann::json j = good;
    f(j);
    WriteFileAtomically(dir / "frame.json", j.dump());
    try {
      (void)ReadFrameSidecar(dir / "frame.json");
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of([](nlohmann::json&) {}), "");
  EXPECT_NE(error_of([](nlohmann::json& j) { j["X_MC"]["R"][0][0] = 2; }).find("not orthonormal"),
            std::string::npos);
  EXPECT_NE(error_of([](nlohmann::json& j) { j["X_MC"]["R"][2][2] = 1; }).find("reflection"),
            std::string::npos);
  EXPECT_NE(error_of([](nlohmann::json& j) {
              j["intrinsics"]["width"] = 100000;
            }).find("at most 65536 a side"),
            std::string::npos);
  EXPECT_NE(error_of([](nlohmann::json& j) { j["intrinsics"]["fx"] = -1; }).find("bad intrinsics"),
            std::string::npos);
  EXPECT_NE(error_of([](nlohmann::json& j) {
              j["landing_frame"]["lat_deg"] = 95;
            }).find("latitude beyond +-90"),
            std::string::npos);
}

}  // namespace
}  // namespace trnsim::trn
