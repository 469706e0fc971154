// The south-polar descent (data/scenarios/south_pole_lsam.yaml): LSAM to
// 89.5 S on LDEM_4 with procedural detail, the Sun from the ephemeris 2 deg
// up. It lands at the site; its camera takes frames all the way down, lit
// where the low Sun reaches and shadowed elsewhere; its LIDAR frames see the
// ground. Slow (one descent over LP165P 165x165): labelled e2e.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <string>

#include "core/output.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

TEST(SouthPole, LsamLandsAt89p5SUnderASunTwoDegreesUp) {
  TRNSIM_REQUIRE_SHARED_DATA("LDEM_4.LBL");
  TRNSIM_REQUIRE_SHARED_DATA("LP165P.cof");
  const fs::path dir = testing::MakeTempDir("south_pole");
  const testing::CliResult r = testing::RunCli(
      "run " + (testing::SourceDir() / "data/scenarios/south_pole_lsam.yaml").string() +
      " --no-plots --out " + (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(dir / "run" / "summary.json"));
  EXPECT_EQ(s["outcome"], "landed");
  EXPECT_DOUBLE_EQ(s["site"]["lat_deg"].get<double>(), -89.5);
  EXPECT_LT(s["touchdown"]["position_error_m"].get<double>(), 1.0);
  // The Sun from the ephemeris, as the log reports it at the site.
  const std::string log = ReadTextFile(dir / "run" / "run.log");
  const size_t at = log.find("the Sun from the ephemeris at azimuth");
  ASSERT_NE(at, std::string::npos);
  const size_t el = log.find("elevation ", at);
  ASSERT_NE(el, std::string::npos);
  EXPECT_NEAR(std::stod(log.substr(el + 10)), 2.0, 0.1);
  // Camera frames from 8 km down: every one sees terrain; from high up the
  // whole view can lie in the shadow of the polar relief, lower down most
  // frames have lit ground and shadows both.
  std::ifstream index(dir / "run" / "sensors" / "nav_camera.csv");
  std::string line;
  std::getline(index, line);
  int frames = 0, shadowed = 0, lit_frames = 0;
  while (std::getline(index, line)) {
    // t_s,valid,flag,valid_pixels,lit_pixels,image
    std::vector<std::string> f;
    size_t p = 0;
    for (size_t q; (q = line.find(',', p)) != std::string::npos; p = q + 1)
      f.push_back(line.substr(p, q - p));
    f.push_back(line.substr(p));
    ASSERT_GE(f.size(), 6u) << line;
    if (f[1] != "1") continue;
    ++frames;
    const int valid = std::stoi(f[3]), lit = std::stoi(f[4]);
    EXPECT_EQ(valid, 512 * 512) << line;
    lit_frames += lit > valid / 20;
    shadowed += lit < valid * 95 / 100;
  }
  EXPECT_GE(frames, 30);
  EXPECT_GE(lit_frames, frames * 3 / 4);
  EXPECT_GE(shadowed, frames / 2);
  EXPECT_TRUE(fs::exists(dir / "run" / "sensors" / "hazard_lidar.csv"));
}

}  // namespace
}  // namespace trnsim
