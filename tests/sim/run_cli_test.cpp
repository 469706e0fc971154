// trnsim run through the CLI: outputs, determinism, bad input, outcomes.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

#include <algorithm>

#include "core/output.h"
#include "env/dem.h"
#include "env/geo_raster.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(ReadTextFile(p)); }

std::string Scenario(const std::string& name) {
  return (testing::SourceDir() / "data/scenarios" / name).string();
}

// A scenario variant: the nominal LSAM file with text substitutions, written
// next to the shipped ones' relative paths (into the test's folder, with the
// vehicle path made absolute).
fs::path Variant(const fs::path& dir, const std::string& from, const std::string& to,
                 const std::string& from2 = "", const std::string& to2 = "") {
  std::string text = ReadTextFile(Scenario("nominal_lsam.yaml"));
  const std::string veh = (testing::SourceDir() / "data/vehicles/lsam.yaml").string();
  text.replace(text.find("../vehicles/lsam.yaml"), std::string("../vehicles/lsam.yaml").size(),
               veh);
  if (!from.empty()) {
    const size_t pos = text.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    if (pos != std::string::npos) text.replace(pos, from.size(), to);
  }
  if (!from2.empty()) {
    const size_t pos = text.find(from2);
    EXPECT_NE(pos, std::string::npos) << from2;
    if (pos != std::string::npos) text.replace(pos, from2.size(), to2);
  }
  const fs::path p = dir / "scenario.yaml";
  WriteFileAtomically(p, text);
  return p;
}

TEST(RunCli, NominalLsamWritesEveryOutputAndLands) {
  const fs::path dir = testing::MakeTempDir("run");
  const auto r = testing::RunCli("run " + Scenario("nominal_lsam.yaml") + " --out " + dir.string() +
                                 " --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f :
       {"config.resolved.yaml", "trajectory.csv", "events.json", "summary.json", "run.log",
        "terrain_map.csv", "sensors/altimeter.csv", "sensors/velocimeter.csv"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  const auto s = ReadJson(dir / "summary.json");
  EXPECT_EQ(s["outcome"], "landed");
  EXPECT_LT(s["touchdown"]["position_error_m"].get<double>(), 1.0);
  EXPECT_LE(s["touchdown"]["vertical_speed_mps"].get<double>(), 1.0);
  EXPECT_LE(s["touchdown"]["horizontal_speed_mps"].get<double>(), 0.5);
  EXPECT_NEAR(s["landed_mass_kg"].get<double>(), 27155.0, 0.03 * 27155.0);
  std::vector<std::string> names;
  for (const auto& e : s["events"]) names.push_back(e["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"deorbit", "pdi", "approach", "vertical_descent",
                                             "touchdown"}));
  EXPECT_NEAR(s["events"][1]["altitude_m"].get<double>(), 19300.0, 300.0);
  EXPECT_NEAR(s["events"][2]["height_m"].get<double>(), 1200.0, 50.0);
  EXPECT_NEAR(s["events"][3]["height_m"].get<double>(), 97.0, 3.0);
  EXPECT_GT(s["phases"]["braking"]["delta_v_mps"].get<double>(), 1500.0);
  EXPECT_GT(s["sensors"]["altimeter"]["samples"].get<int>(), 1000);
  const std::string traj = ReadTextFile(dir / "trajectory.csv");
  EXPECT_EQ(
      traj.substr(0, traj.find('\n')),
      "t_s,phase,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,east_m,north_m,up_m,lat_deg,lon_deg,altitude_m,"
      "height_m,speed_mps,mass_kg,thrust_n,throttle");
  EXPECT_NE(ReadTextFile(dir / "run.log").find("targeter iter"), std::string::npos);
  const auto ev = ReadJson(dir / "events.json");
  ASSERT_TRUE(ev.is_array());
  EXPECT_EQ(ev.size(), 5u);
}

TEST(RunCli, EmbeddedNominalRunsIntoRunNominalWithPlots) {
  const fs::path dir = testing::MakeTempDir("embedded");
  const auto r =
      testing::RunCli("--help >/dev/null; cd '" + dir.string() + "' && '" TRNSIM_CLI_PATH "' run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(ReadJson(dir / "run-nominal/summary.json")["outcome"], "landed");
  EXPECT_TRUE(fs::exists(dir / "run-nominal/plots/altitude.png")) << r.output;
  EXPECT_TRUE(fs::exists(dir / "run-nominal/plots/topo_map.png")) << r.output;
  // The embedded world has procedural detail; with beams only (altimeter,
  // velocimeter) the run builds no Embree scene, and the detail tiles it made
  // are logged.
  EXPECT_NE(r.output.find("terrain detail cache:"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("embree scene:"), std::string::npos) << r.output;
}

TEST(RunCli, OptimizerModeSavesPropellantAgainstTheNominal) {
  const fs::path dir = testing::MakeTempDir("opt");
  const fs::path sc =
      Variant(dir, "peak_throttle: 0.99",
              "peak_throttle: 0.99\n  optimize_propellant: true\n  optimize_iterations: 6");
  const auto r =
      testing::RunCli("run " + sc.string() + " --no-plots --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = ReadJson(dir / "out/summary.json");
  EXPECT_EQ(s["outcome"], "landed");
  const auto& o = s["targeting"]["optimizer"];
  ASSERT_TRUE(o.is_object());
  EXPECT_GT(o["saving_kg"].get<double>(), 0.0);
  EXPECT_LE(o["peak_throttle"].get<double>(), 1.0 + 1e-6);
  EXPECT_NE(r.output.find("saving"), std::string::npos);
}

TEST(RunCli, TwoRunsProduceIdenticalBytes) {
  const fs::path a = testing::MakeTempDir("a"), b = testing::MakeTempDir("b");
  const std::string sc = Scenario("nominal_robotic.yaml");
  ASSERT_EQ(testing::RunCli("run " + sc + " --out " + a.string() + " --no-plots").exit_code, 0);
  ASSERT_EQ(testing::RunCli("run " + sc + " --out " + b.string() + " --no-plots").exit_code, 0);
  int compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    if (rel == "run.log") continue;  // carries wall-clock timestamps
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    EXPECT_EQ(ReadTextFile(e.path()), ReadTextFile(b / rel)) << rel;
    ++compared;
  }
  EXPECT_GE(compared, 7);
}

TEST(RunCli, RayCastCameraRendersOnTheRunsEmbreeScene) {
  const fs::path dir = testing::MakeTempDir("run_raycast_camera");
  WriteFileAtomically(dir / "cam.yaml",
                      "width: 64\nheight: 48\nfov_deg: 30\nbits: 8\nrenderer: raycast\n");
  const fs::path sc = Variant(
      dir, "  velocimeter: {rate_hz: 5}\n",
      "  velocimeter: {rate_hz: 5}\n  cam: {type: camera, camera: " + (dir / "cam.yaml").string() +
          ", rate_hz: 0.1, phases: [approach], max_height_m: 2000}\n");
  const auto r =
      testing::RunCli("run " + sc.string() + " --no-plots --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("renderer raycast"), std::string::npos) << r.output;
  const std::string index = ReadTextFile(dir / "out/sensors/cam.csv");
  EXPECT_NE(index.find("cam_000000.png"), std::string::npos) << index;
  const auto j = ReadJson(dir / "out/images/cam_000000.json");
  EXPECT_TRUE(j["valid"].get<bool>()) << j["flag"];
  EXPECT_EQ(j["renderer_backend"], "raycast");
  EXPECT_GT(j["lit_pixels"].get<int>(), 64 * 48 / 2);
  EXPECT_TRUE(fs::exists(dir / "out/images/cam_000000.png"));
}

TEST(RunCli, BadInputIsOneClearErrorWithExitCode2) {
  const fs::path dir = testing::MakeTempDir("bad");
  struct Case {
    std::string from, to, expect;
  };
  const std::vector<Case> cases{
      {"site: {lat_deg: 0.0, lon_deg: 23.5}\n", "", "'site': missing required key"},
      {"pdi: {altitude_m: 19300}", "pdi: {altitude_m: 19300, colour: red}",
       "pdi.colour': unknown key"},
      {"nav: {mode: perfect}", "nav: {mode: perfect}\nsurprise: 1", "surprise': unknown key"},
  };
  for (const auto& c : cases) {
    const fs::path sc = Variant(dir, c.from, c.to);
    const auto r =
        testing::RunCli("run " + sc.string() + " --out " + (dir / "out").string() + " --no-plots");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
  }
  // Impossible vehicles.
  const fs::path veh = dir / "weak.yaml";
  WriteFileAtomically(veh,
                      "name: weak\nmass_kg: 42284\npropellant_kg: 17399\n"
                      "main_engine: {count: 4, thrust_n: 5000, isp_s: 440}\n");
  auto sc = Variant(dir, "vehicle: ", "vehicle: " + veh.string() + "\n#");
  auto r = testing::RunCli("run " + sc.string() + " --no-plots --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("thrust-to-weight too low"), std::string::npos) << r.output;
  WriteFileAtomically(veh,
                      "name: neg\nmass_kg: -1\npropellant_kg: 0\n"
                      "main_engine: {count: 4, thrust_n: 5000, isp_s: 440}\n");
  r = testing::RunCli("run " + sc.string() + " --no-plots --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("mass_kg"), std::string::npos) << r.output;
  WriteFileAtomically(veh, "name: novehicle\nmass_kg: 1000\n");
  r = testing::RunCli("run " + sc.string() + " --no-plots --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("missing required key"), std::string::npos) << r.output;
  // A missing scenario file.
  r = testing::RunCli("run " + (dir / "nope.yaml").string() + " --no-plots");
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST(RunCli, SiteOutsideTheDemIsAClearError) {
  // A small regional DEM around (10 N, 10 E) that does not cover the site.
  const fs::path dir = testing::MakeTempDir("dem");
  const GeoRaster raster(MakeLocalGrid(10.0 * kDegToRad, 10.0 * kDegToRad, 4000.0, 4000.0, 100.0),
                         5.0f);
  WriteDem(raster, dir / "regional.tif");
  const fs::path sc = Variant(dir, "  base: ellipsoid\n  layers:",
                              "  base: " + (dir / "regional.tif").string() + "\n  layers:");
  const auto r =
      testing::RunCli("run " + sc.string() + " --no-plots --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("regional.tif"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("site"), std::string::npos) << r.output;
  size_t error_lines = 0;  // one error line (the rest is the log)
  for (size_t p = r.output.find("trnsim: "); p != std::string::npos;
       p = r.output.find("trnsim: ", p + 1)) {
    ++error_lines;
  }
  EXPECT_EQ(error_lines, 1u) << r.output;
}

TEST(RunCli, RunningOutOfPropellantIsReportedNotSilent) {
  const fs::path dir = testing::MakeTempDir("prop");
  const fs::path veh = dir / "short.yaml";
  WriteFileAtomically(veh,
                      "name: short\nmass_kg: 42284\npropellant_kg: 12000\n"
                      "main_engine: {count: 4, thrust_n: 66700, isp_s: 440}\n");
  const fs::path sc = Variant(dir, "vehicle: ", "vehicle: " + veh.string() + "\n#");
  const auto r =
      testing::RunCli("run " + sc.string() + " --no-plots --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = ReadJson(dir / "out/summary.json");
  EXPECT_EQ(s["outcome"], "out_of_propellant");
  EXPECT_TRUE(s["touchdown"].is_null());
  EXPECT_NEAR(s["propellant_remaining_kg"].get<double>(), 0.0, 1e-3);
}

TEST(RunCli, UnmeetableGatesFailTargetingWithExitCode2) {
  const fs::path dir = testing::MakeTempDir("gates");
  // Enough thrust to hover at touchdown (48 kN > 40 kN), far too little to
  // brake from orbital speed before the ground: no braking profile meets the gate.
  const fs::path veh = dir / "weak.yaml";
  WriteFileAtomically(veh,
                      "name: weak\nmass_kg: 42284\npropellant_kg: 17399\n"
                      "main_engine: {count: 4, thrust_n: 12000, isp_s: 440}\n");
  const fs::path sc = Variant(dir, "vehicle: ", "vehicle: " + veh.string() + "\n#");
  const auto r =
      testing::RunCli("run " + sc.string() + " --no-plots --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("gates cannot be met"), std::string::npos) << r.output;
  EXPECT_EQ(ReadJson(dir / "out/summary.json")["outcome"], "targeting_failed");
}

TEST(RunCli, LolaScenarioLandsWithRealGravityAndTerrain) {
  TRNSIM_REQUIRE_SHARED_DATA("LDEM_4.LBL");
  TRNSIM_REQUIRE_SHARED_DATA("LP165P.cof");
  const fs::path dir = testing::MakeTempDir("lola");
  const auto r = testing::RunCli("run " + Scenario("nominal_lsam_lola.yaml") + " --out " +
                                 dir.string() + " --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = ReadJson(dir / "summary.json");
  EXPECT_EQ(s["outcome"], "landed") << s["reason"];
  EXPECT_LT(s["touchdown"]["position_error_m"].get<double>(), 1.0);
  EXPECT_LE(s["touchdown"]["vertical_speed_mps"].get<double>(), 1.0);
  EXPECT_LE(s["touchdown"]["horizontal_speed_mps"].get<double>(), 0.5);
  EXPECT_NEAR(s["landed_mass_kg"].get<double>(), 27155.0, 0.03 * 27155.0);
  EXPECT_NEAR(s["events"][1]["altitude_m"].get<double>(), 19300.0, 300.0);
}

}  // namespace
}  // namespace trnsim
