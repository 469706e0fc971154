// The closed loop: data/scenarios/closed_loop_lsam.yaml (EKF) and
// closed_loop_lsam_smoother.yaml (sliding-window smoother) flown on the
// navigation filter through `trnsim run`: each lands, the estimate stays
// within its covariance, and the run writes nav/estimate.csv,
// nav/updates.csv and the summary's nav block.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <ostream>
#include <string>
#include <vector>

#include "core/output.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

struct Estimator {
  const char* scenario;
  const char* name;
};

void PrintTo(const Estimator& e, std::ostream* os) { *os << e.name; }

class ClosedLoop : public ::testing::TestWithParam<Estimator> {};

TEST_P(ClosedLoop, LsamLandsOnTheFilter) {
  const fs::path dir = testing::MakeTempDir(std::string("closed_loop_") + GetParam().name);
  const std::string scenario =
      (testing::SourceDir() / "data/scenarios" / GetParam().scenario).string();
  const auto r =
      testing::RunCli("run " + scenario + " --out " + dir.string() + " --no-plots --progress-s 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(dir / "summary.json"));
  EXPECT_EQ(s["outcome"], "landed") << s["reason"];
  ASSERT_TRUE(s.contains("nav"));
  const nlohmann::json& nav = s["nav"];
  EXPECT_EQ(nav["mode"], "filter");
  EXPECT_EQ(nav["estimator"], GetParam().name);
  if (std::string(GetParam().name) == "smoother") {
    // A solve at every keyframe with a measurement, the window kept at 20.
    EXPECT_GT(nav["smoother"]["solves"].get<long>(), 500);
    EXPECT_GT(nav["smoother"]["marginalized"].get<long>(), 500);
    EXPECT_GE(nav["smoother"]["iterations_per_solve"].get<double>(), 1.0);
    EXPECT_LE(nav["smoother"]["iterations_per_solve"].get<double>(), 22.0);  // two passes of 10 + 1
  }
  // The altimeter and velocimeter hold the estimate near the ground.
  EXPECT_LT(nav["touchdown_position_error_m"].get<double>(), 50.0);
  EXPECT_LT(nav["touchdown_velocity_error_mps"].get<double>(), 0.3);
  // One run's time-average NEES: correlated in time, so only a loose bound.
  EXPECT_GT(nav["nees_mean"].get<double>(), 0.3);
  EXPECT_LT(nav["nees_mean"].get<double>(), 30.0);
  EXPECT_GT(nav["updates"]["altimeter"]["accepted"].get<long>(), 100);
  EXPECT_GT(nav["updates"]["velocimeter"]["accepted"].get<long>(), 50);
  // Landing error (truth vs target) of tens of metres without TRN.
  EXPECT_LT(s["touchdown"]["position_error_m"].get<double>(), 300.0);
  // The CSVs.
  std::ifstream est(dir / "nav" / "estimate.csv");
  std::string header;
  std::getline(est, header);
  EXPECT_NE(header.find("err_px_m"), std::string::npos);
  std::ifstream up(dir / "nav" / "updates.csv");
  std::getline(up, header);
  EXPECT_EQ(header,
            "t_s,type,sensor,dim,innovation_1,innovation_2,innovation_3,nis,accepted,reason");
  std::string row;
  long rows = 0;
  while (std::getline(up, row)) ++rows;
  EXPECT_GT(rows, 150);
  // NIS per update type over the accepted updates, with the band of its mean.
  for (const char* type : {"altimeter", "velocimeter"}) {
    const nlohmann::json& n = nav["nis"][type];
    EXPECT_EQ(n["count"].get<long>(), nav["updates"][type]["accepted"].get<long>()) << type;
    EXPECT_GT(n["mean"].get<double>(), 0.0) << type;
    EXPECT_LT(n["band_95"][0].get<double>(), n["band_95"][1].get<double>()) << type;
    const bool in = n["mean"].get<double>() >= n["band_95"][0].get<double>() &&
                    n["mean"].get<double>() <= n["band_95"][1].get<double>();
    EXPECT_EQ(n["in_band"].get<bool>(), in) << type;
  }
  // The smoother flies with the EKF beside it on the same measurements
  // (nav.baseline's default); the EKF flies alone.
  const bool smoother = std::string(GetParam().name) == "smoother";
  EXPECT_EQ(nav.contains("baseline"), smoother);
  EXPECT_EQ(fs::exists(dir / "nav" / "baseline_estimate.csv"), smoother);
  EXPECT_EQ(fs::exists(dir / "nav" / "baseline_updates.csv"), smoother);
  if (smoother) {
    const nlohmann::json& b = nav["baseline"];
    EXPECT_EQ(b["estimator"], "ekf");
    EXPECT_FALSE(b.contains("smoother"));
    // Same measurements: the same updates offered, and both near the ground.
    for (const char* type : {"altimeter", "velocimeter"}) {
      const long offered = nav["updates"][type]["accepted"].get<long>() +
                           nav["updates"][type]["rejected"].get<long>() +
                           nav["updates"][type]["invalid"].get<long>();
      const long offered_b = b["updates"][type]["accepted"].get<long>() +
                             b["updates"][type]["rejected"].get<long>() +
                             b["updates"][type]["invalid"].get<long>();
      EXPECT_EQ(offered, offered_b) << type;
    }
    EXPECT_LT(b["touchdown_position_error_m"].get<double>(), 50.0);
    EXPECT_LT(b["touchdown_velocity_error_mps"].get<double>(), 0.3);
    // One baseline row per flying row, at the same times.
    auto times = [](const fs::path& p) {
      std::ifstream in(p);
      std::string line;
      std::getline(in, line);
      std::vector<std::string> t;
      while (std::getline(in, line)) t.push_back(line.substr(0, line.find(',')));
      return t;
    };
    const std::vector<std::string> t_fly = times(dir / "nav" / "estimate.csv");
    EXPECT_GT(t_fly.size(), 1000u);
    EXPECT_EQ(times(dir / "nav" / "baseline_estimate.csv"), t_fly);
  }
  // The resolved configuration replays the filter's settings.
  const std::string resolved = ReadTextFile(dir / "config.resolved.yaml");
  EXPECT_NE(resolved.find(std::string("nav: {mode: filter, estimator: ") + GetParam().name +
                          ", baseline: " + (smoother ? "ekf" : "none")),
            std::string::npos);
}

// Faults in the closed loop: an altimeter dropout in the braking phase and a
// velocimeter bias jump near the ground. The filter does not diverge (the
// run lands), the dropout shows as invalid altimeter samples, and the jumped
// velocimeter is refused by the gate rather than absorbed.
TEST_P(ClosedLoop, LsamLandsThroughSensorFaults) {
  const fs::path dir = testing::MakeTempDir(std::string("closed_loop_faults_") + GetParam().name);
  std::string text = ReadTextFile(testing::SourceDir() / "data/scenarios" / GetParam().scenario);
  const std::string rel = "../vehicles/lsam.yaml";
  text.replace(text.find(rel), rel.size(),
               (testing::SourceDir() / "data/vehicles/lsam.yaml").string());
  const std::string sensor = "../sensors/imu.yaml";
  text.replace(text.find(sensor), sensor.size(),
               (testing::SourceDir() / "data/sensors/imu.yaml").string());
  text +=
      "faults:\n"
      "  altimeter_dropout: {from_s: 100, to_s: 200}\n"
      "  velocimeter_bias_jump: {at_s: 300, bias_mps: [1.0, 0, 0]}\n";
  WriteFileAtomically(dir / "scenario.yaml", text);
  const auto r = testing::RunCli("run " + (dir / "scenario.yaml").string() + " --out " +
                                 (dir / "out").string() + " --no-plots --progress-s 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(dir / "out" / "summary.json"));
  EXPECT_EQ(s["outcome"], "landed") << s["reason"];
  const nlohmann::json& nav = s["nav"];
  EXPECT_LT(nav["touchdown_position_error_m"].get<double>(), 100.0);
  EXPECT_LT(nav["touchdown_velocity_error_mps"].get<double>(), 0.5);
  double t_pdi = 0.0;
  for (const auto& e : s["events"]) {
    if (e["name"] == "pdi") t_pdi = e["time_s"].get<double>();
  }
  ASSERT_GT(t_pdi, 0.0);
  // Inside the dropout every altimeter sample is invalid (100 s at 5 Hz).
  std::ifstream up(dir / "out" / "nav" / "updates.csv");
  std::string row;
  std::getline(up, row);
  long dropped = 0, accepted_inside = 0;
  while (std::getline(up, row)) {
    const double t = std::stod(row.substr(0, row.find(',')));
    if (row.find(",altimeter,") == std::string::npos) continue;
    if (t < t_pdi + 100.5 || t > t_pdi + 199.5) continue;
    auto ends_with = [&](const std::string& tail) {
      return row.size() >= tail.size() &&
             row.compare(row.size() - tail.size(), tail.size(), tail) == 0;
    };
    if (ends_with(",0,invalid")) ++dropped;
    if (ends_with(",1,")) ++accepted_inside;
  }
  EXPECT_GE(dropped, 490);
  EXPECT_EQ(accepted_inside, 0);
  EXPECT_GT(nav["updates"]["velocimeter"]["rejected"].get<long>(), 0);
  EXPECT_NE(ReadTextFile(dir / "out" / "config.resolved.yaml").find("faults: {altimeter_dropout"),
            std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Estimators, ClosedLoop,
                         ::testing::Values(Estimator{"closed_loop_lsam.yaml", "ekf"},
                                           Estimator{"closed_loop_lsam_smoother.yaml", "smoother"}),
                         [](const ::testing::TestParamInfo<Estimator>& i) {
                           return std::string(i.param.name);
                         });

}  // namespace
}  // namespace trnsim
