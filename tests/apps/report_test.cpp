// trnsim report on a tiny synthetic run directory (a few rows of each input).

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/output.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

constexpr const char* kPlots[] = {"altitude", "altimeter", "velocimeter_horizontal",
                                  "velocimeter_vertical", "topo_map"};

/// Writes a synthetic run directory in the formats README.md documents.
void WriteSyntheticRun(const fs::path& dir) {
  std::string traj =
      "t_s,phase,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,east_m,north_m,up_m,lat_deg,lon_deg,"
      "altitude_m,height_m,speed_mps,mass_kg,thrust_n,throttle\n";
  std::string alt = "t_s,valid,truth_range_m,measured_range_m,truth_height_m\n";
  std::string vel =
      "t_s,valid,truth_e_mps,truth_n_mps,truth_u_mps,measured_e_mps,measured_n_mps,"
      "measured_u_mps\n";
  const char* phases[] = {"coast",    "braking",          "braking",
                          "approach", "vertical_descent", "touchdown"};
  for (int i = 0; i < 6; ++i) {
    const double t = 100.0 * i, h = 20000.0 * (5 - i) / 5.0;
    traj += fmt::format("{},{},1738540,0,{},0,1600,0,{},{},{},0,0,{},{},{},{},200000,0.8\n", t,
                        phases[i], h, -4000.0 * (5 - i), 10.0 * i, h, h, h - 20.0,
                        1600.0 * (5 - i) / 5.0, 42000.0 - 2000.0 * i);
    alt += fmt::format("{},{},{},{},{}\n", t, i > 0 ? 1 : 0, h, i > 0 ? h + 1.0 : NAN, h - 20.0);
    vel += fmt::format("{},{},{},1,-5,{},1.1,-5.2\n", t, i > 2 ? 1 : 0, 100.0 - i,
                       i > 2 ? 100.0 - i + 0.05 : NAN);
  }
  WriteFileAtomically(dir / "trajectory.csv", traj);
  WriteFileAtomically(dir / "sensors" / "altimeter.csv", alt);
  WriteFileAtomically(dir / "sensors" / "velocimeter.csv", vel);
  WriteFileAtomically(dir / "events.json",
                      R"([{"name":"pdi","time_s":100,"altitude_m":19300,"height_m":19280,)"
                      R"("speed_mps":1690,"mass_kg":40000},{"name":"touchdown","time_s":500,)"
                      R"("altitude_m":20,"height_m":0,"speed_mps":0.5,"mass_kg":30000}])");
  std::string map = "east_m,north_m,height_m\n";
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 5; ++i) {
      map += fmt::format("{},{},{}\n", -12000.0 + 6000.0 * i, -12000.0 + 6000.0 * j,
                         50.0 * std::sin(i) * std::cos(j));
    }
  }
  WriteFileAtomically(dir / "terrain_map.csv", map);
}

TEST(Report, WritesTheFivePlotsOfASyntheticRun) {
  const fs::path dir = testing::MakeTempDir("run");
  WriteSyntheticRun(dir);
  const testing::CliResult r = testing::RunCli("report '" + dir.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : kPlots) {
    const fs::path png = dir / "plots" / (std::string(name) + ".png");
    ASSERT_TRUE(fs::exists(png)) << png;
    EXPECT_GT(fs::file_size(png), 10000u) << png;  // a real figure, not an empty file
    EXPECT_FALSE(fs::exists(dir / "plots" / (std::string(name) + ".partial.png")));
    // PNG signature.
    EXPECT_EQ(ReadTextFile(png).substr(1, 3), "PNG") << png;
  }
}

TEST(Report, WorksWithoutSensorLogsOrTerrainMap) {
  const fs::path dir = testing::MakeTempDir("run_bare");
  WriteSyntheticRun(dir);
  fs::remove_all(dir / "sensors");
  fs::remove(dir / "terrain_map.csv");
  const testing::CliResult r = testing::RunCli("report '" + dir.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : kPlots) {
    EXPECT_TRUE(fs::exists(dir / "plots" / (std::string(name) + ".png"))) << name;
  }
}

TEST(Report, DirectoryWithoutTrajectoryIsBadInput) {
  const fs::path dir = testing::MakeTempDir("not_a_run");
  const testing::CliResult r = testing::RunCli("report '" + dir.string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("trajectory.csv"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "plots"));
}

TEST(Report, MalformedTrajectoryIsBadInput) {
  const fs::path dir = testing::MakeTempDir("bad_run");
  WriteFileAtomically(dir / "trajectory.csv", "t_s,phase\n0,coast\n");
  const testing::CliResult r = testing::RunCli("report '" + dir.string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("altitude_m"), std::string::npos) << r.output;  // names a missing column
}

TEST(Report, MissingPythonIsAnEnvironmentFailure) {
  const fs::path dir = testing::MakeTempDir("run_nopython");
  WriteSyntheticRun(dir);
  ::setenv("TRNSIM_PLOT_PYTHON", "/nonexistent/python3", 1);  // the child inherits it
  const testing::CliResult r = testing::RunCli("report '" + dir.string() + "'");
  ::unsetenv("TRNSIM_PLOT_PYTHON");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("matplotlib"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace trnsim
