// The TRN model in the loop: nominal_lsam_trn flown end to end (fix error,
// availability and worst fix against the targets, in map pixels), and
// the model's configuration errors.

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/errors.h"
#include "core/output.h"
#include "sim/run.h"
#include "sim/scenario.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

struct Row {
  double t_s = 0;
  bool ok = false;
  Eigen::Vector3d fix, truth, sigma;
  int inliers = 0;
};

std::vector<Row> ReadTrnCsv(const std::filesystem::path& path) {
  std::istringstream in(ReadTextFile(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "t_s,status,method,fix_e_m,fix_n_m,fix_u_m,truth_e_m,truth_n_m,truth_u_m,sigma_e_m,"
            "sigma_n_m,sigma_u_m,inliers,score,runtime_ms,prior_offset_sigma");
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) f.push_back(c);
    if (f.size() != 16) continue;
    Row r;
    r.t_s = std::stod(f[0]);
    r.ok = f[1] == "ok";
    r.fix = {std::stod(f[3]), std::stod(f[4]), std::stod(f[5])};
    r.truth = {std::stod(f[6]), std::stod(f[7]), std::stod(f[8])};
    r.sigma = {std::stod(f[9]), std::stod(f[10]), std::stod(f[11])};
    r.inliers = std::stoi(f[12]);
    rows.push_back(r);
  }
  return rows;
}

TEST(TrnModel, NominalLsamTrnMeetsTheFixTargets) {
  const auto dir = testing::MakeTempDir("trn_model_nominal");
  const ScenarioConfig sc =
      LoadScenarioFile(testing::SourceDir() / "data/scenarios/nominal_lsam_trn.yaml");
  RunScenario(sc, dir);
  const std::vector<Row> rows = ReadTrnCsv(dir / "sensors" / "trn.csv");
  // Frames every 5 s from 8 km to 500 m above the terrain: about 28.
  ASSERT_GE(rows.size(), 20u);
  int ok = 0;
  double ss_px = 0, max_px = 0;
  for (const Row& r : rows) {
    EXPECT_LE(r.truth.z(), 8100.0);
    EXPECT_GE(r.truth.z(), 450.0);
    if (!r.ok) continue;
    ++ok;
    // The map used has 12 m/px above ~3 km and 6 m/px below (its sigma floor is a quarter pixel).
    const double gsd = r.sigma.x() > 2.5 ? 12.0 : 6.0;
    const double e_px = (r.fix - r.truth).head<2>().norm() / gsd;
    ss_px += e_px * e_px;
    max_px = std::max(max_px, e_px);
    EXPECT_GE(r.inliers, 15);
    // The covariance the filter will use covers the error (3 sigma per axis).
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(std::abs(r.fix[i] - r.truth[i]), 3.0 * r.sigma[i])
          << "t = " << r.t_s << " axis " << i;
    }
  }
  const double availability = double(ok) / rows.size();
  EXPECT_GE(availability, 0.95);
  EXPECT_LE(std::sqrt(ss_px / ok), 1.0);
  EXPECT_LE(max_px, 5.0);
}

TEST(TrnModel, RejectsBadConfigurationNamingTheKey) {
  // nominal_lsam (small terrain: the errors come before any flight) with the TRN block.
  const std::string trn =
      ReadTextFile(testing::SourceDir() / "data/scenarios/nominal_lsam_trn.yaml");
  const size_t b = trn.find("  trn:"), e = trn.find("output:", b);
  ASSERT_NE(b, std::string::npos);
  std::string base = ReadTextFile(testing::SourceDir() / "data/scenarios/nominal_lsam.yaml");
  const std::string anchor = "  velocimeter: {rate_hz: 5}\n";
  base.insert(base.find(anchor) + anchor.size(), trn.substr(b, e - b));
  auto expect_key = [&](const std::string& from, const std::string& to, const std::string& key) {
    std::string text = base;
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    // Relative paths of the scenario resolved against data/scenarios.
    for (size_t p = text.find("../"); p != std::string::npos; p = text.find("../", p + 1)) {
      text.replace(p, 3, (testing::SourceDir() / "data").string() + "/");
    }
    const auto dir = testing::MakeTempDir("trn_model_config");
    const auto path = dir / "scenario.yaml";
    WriteFileAtomically(path, text);
    try {
      const ScenarioConfig sc = LoadScenarioFile(path);
      RunScenario(sc, dir / "run");
      ADD_FAILURE() << "no error for " << to;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect_key("method: auto", "method: surf", "method");
  expect_key("prior_sigma_m: 100", "prior_sigma_m: -1", "prior_sigma_m");
  expect_key("prior: truth_error", "prior: guess", "prior");
  expect_key("prior: truth_error", "prior: navigation\n    prior_sigma_min_m: 0",
             "prior_sigma_min_m");
  expect_key("prior: truth_error", "prior: navigation\n    prior_sigma_max_m: 10",
             "prior_sigma_max_m");
  expect_key("prior: truth_error", "prior: truth_error\n    prior_check: ignore", "prior_check");
  expect_key("map_sun_offset_deg: [20, 5]", "map_sun_offset_deg: [20, 80]", "map_sun_offset_deg");
}

}  // namespace
}  // namespace trnsim
