// trnsim gravity: JSON line, --points round trip with per-row degrees, errors.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/frames.h"
#include "core/output.h"
#include "env/gravity.h"
#include "env/gravity_field.h"
#include "env/gravity_sh.h"
#include "env/moon.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

using testing::RunCli;

std::vector<std::vector<std::string>> ReadCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    rows.push_back(f);
  }
  return rows;
}

TEST(GravityCli, JsonLineMatchesTheLibrary) {
  const auto r = RunCli("gravity --model builtin --degree 6 --lat 26.1 --lon 3.6 --alt 15000");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  const Eigen::Vector3d p =
      Ellipsoid::Moon().CalcCartesian({26.1 * kDegToRad, 3.6 * kDegToRad, 15000.0});
  double U = 0.0;
  Eigen::Vector3d a;
  MakeGravityModel("builtin", 6)->CalcPotentialAndAcceleration(p, &U, &a);
  EXPECT_EQ(j.at("N").get<int>(), 6);
  EXPECT_EQ(j.at("x_m").get<double>(), p.x());
  EXPECT_EQ(j.at("z_m").get<double>(), p.z());
  EXPECT_EQ(j.at("U").get<double>(), U);  // full precision survives the JSON
  EXPECT_EQ(j.at("ax").get<double>(), a.x());
  EXPECT_EQ(j.at("ay").get<double>(), a.y());
  EXPECT_EQ(j.at("az").get<double>(), a.z());
  EXPECT_NEAR(a.norm(), 1.60, 0.02);  // 15 km up
  // Keys in the documented order.
  EXPECT_LT(r.output.find("\"x_m\""), r.output.find("\"az\""));
}

TEST(GravityCli, PointsRoundTripWithPerRowDegrees) {
  const auto dir = testing::MakeTempDir("points");
  WriteFileAtomically(dir / "in.csv",
                      "name,x_m,y_m,z_m,N\n"
                      "low, 1740000.0, 10000.5, -20000.25, 2\n"
                      "\n"
                      "high,-1.2e6,1.1e6,0.7e6,8\n");
  const auto r = RunCli("gravity --model builtin --points '" + (dir / "in.csv").string() +
                        "' --out '" + (dir / "out.csv").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv.partial"));
  const auto rows = ReadCsv(ReadTextFile(dir / "out.csv"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0],
            (std::vector<std::string>{"name", "x_m", "y_m", "z_m", "N", "U", "ax", "ay", "az"}));
  const SphericalHarmonicGravity field(BuiltinLp165pCoefficients(), -1);
  const std::vector<Eigen::Vector3d> points{{1740000.0, 10000.5, -20000.25},
                                            {-1.2e6, 1.1e6, 0.7e6}};
  const int degrees[] = {2, 8};
  for (int i = 0; i < 2; ++i) {
    const auto& row = rows[i + 1];
    ASSERT_EQ(row.size(), 9u);
    EXPECT_EQ(std::stoi(row[4]), degrees[i]);
    EXPECT_EQ(std::stod(row[1]), points[i].x());
    EXPECT_EQ(std::stod(row[3]), points[i].z());
    const SphericalHarmonicGravity model(BuiltinLp165pCoefficients(), degrees[i]);
    double U = 0.0;
    Eigen::Vector3d a;
    model.CalcPotentialAndAcceleration(points[i], &U, &a);
    EXPECT_EQ(std::stod(row[5]), U) << row[5];
    EXPECT_EQ(std::stod(row[6]), a.x());
    EXPECT_EQ(std::stod(row[7]), a.y());
    EXPECT_EQ(std::stod(row[8]), a.z());
  }
  EXPECT_EQ(rows[1][0], "low");
  EXPECT_EQ(rows[2][0], "high");
  // The two degrees give different numbers at the same point (truncation is real).
  EXPECT_NE(rows[1][5], rows[2][5]);
  // Without --out the same CSV goes to stdout.
  const auto r2 = RunCli("gravity --model builtin --points '" + (dir / "in.csv").string() + "'");
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  EXPECT_EQ(r2.output, ReadTextFile(dir / "out.csv"));
}

TEST(GravityCli, BadInputExitsTwoNamingTheLine) {
  const auto dir = testing::MakeTempDir("bad");
  const std::string in = (dir / "in.csv").string();
  auto run = [&](const std::string& text, const std::string& extra = "") {
    WriteFileAtomically(in, text);
    return RunCli("gravity --model builtin --points '" + in + "'" + extra);
  };
  auto r = run("name,x_m,y_m,z_m,N\na,1.74e6,0,0,2\nb,1.74e6,0x,0,2\n");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("in.csv: line 3: bad number '0x' in column y_m"), std::string::npos)
      << r.output;
  r = run("name,x_m,y_m,z_m\na,1.74e6,0,0\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("line 1: header lacks column 'N'"), std::string::npos) << r.output;
  r = run("name,x_m,y_m,z_m,N\na,1.74e6,0,0,9\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("line 2: N = 9 exceeds the degree 8"), std::string::npos) << r.output;
  r = run("name,x_m,y_m,z_m,N\na,1.74e6,0,0\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("line 2: 4 fields"), std::string::npos) << r.output;
  // One line of output for each error.
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1);
  r = RunCli("gravity --model builtin --degree 9 --lat 0 --lon 0 --alt 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = RunCli("gravity --model builtin --lat 0 --lon 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("go together"), std::string::npos) << r.output;
  r = RunCli("gravity --model /no/such.cof --lat 0 --lon 0 --alt 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/no/such.cof"), std::string::npos) << r.output;
  r = RunCli("gravity --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--points"), std::string::npos);
}

TEST(GravityCli, Lp165pFileAtFullDegree) {
  TRNSIM_REQUIRE_SHARED_DATA("LP165P.cof");
  const std::string file = (testing::SharedDataDir() / "moon" / "LP165P.cof").string();
  const auto r = RunCli("gravity --model '" + file + "' --lat -89.9 --lon 45 --alt 100000");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j.at("N").get<int>(), 165);
  const Eigen::Vector3d a(j.at("ax").get<double>(), j.at("ay").get<double>(),
                          j.at("az").get<double>());
  EXPECT_NEAR(a.norm(), 4.902801056e12 / std::pow(1738000.0 + 100000.0, 2), 0.01);
}

}  // namespace
}  // namespace trnsim
