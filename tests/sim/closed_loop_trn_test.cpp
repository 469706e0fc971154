// The TRN loop closed: data/scenarios/closed_loop_lsam_trn.yaml flown through
// `trnsim run` on the navigation filter, the TRN model registering each frame
// from the filter's estimate. The filter accepts the fixes, and the
// navigation and landing errors at touchdown are metres where the same
// descent without TRN (closed_loop_lsam) ends tens to hundreds of metres off.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/output.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

TEST(ClosedLoopTrn, LsamLandsOnTheFixes) {
  const fs::path dir = testing::MakeTempDir("closed_loop_trn");
  const std::string scenario =
      (testing::SourceDir() / "data/scenarios/closed_loop_lsam_trn.yaml").string();
  const auto r =
      testing::RunCli("run " + scenario + " --out " + dir.string() + " --no-plots --progress-s 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(dir / "summary.json"));
  EXPECT_EQ(s["outcome"], "landed") << s["reason"];
  ASSERT_TRUE(s.contains("nav"));
  const nlohmann::json& nav = s["nav"];
  EXPECT_EQ(nav["mode"], "filter");
  ASSERT_TRUE(nav["updates"].contains("trn")) << nav.dump();
  const nlohmann::json& trn = nav["updates"]["trn"];
  // Frames every 5 s from 8 km to 500 m (about 28): most become accepted fixes.
  EXPECT_GE(trn["accepted"].get<long>(), 20);
  // The first fixes, against the estimate of the braking phase, may be gated.
  EXPECT_LE(trn["rejected"].get<long>(), 6);
  // nav/updates.csv holds one row per published fix: accepted, gated or invalid.
  std::ifstream up(dir / "nav" / "updates.csv");
  std::string row;
  long trn_rows = 0, trn_accepted = 0;
  while (std::getline(up, row)) {
    std::vector<std::string> f;
    std::stringstream ls(row);
    std::string c;
    while (std::getline(ls, c, ',')) f.push_back(c);
    if (f.size() < 9 || f[1] != "trn") continue;
    ++trn_rows;
    if (f[8] == "1") ++trn_accepted;
  }
  EXPECT_EQ(trn_accepted, trn["accepted"].get<long>());
  EXPECT_EQ(trn_rows,
            trn["accepted"].get<long>() + trn["rejected"].get<long>() + trn["invalid"].get<long>());
  // Touchdown: the estimate and the landing are within metres (measured 2.0 m
  // and 1.3 m; seeds 1-3 of closed_loop_lsam end 2.7-312 m off without TRN).
  EXPECT_LT(nav["touchdown_position_error_m"].get<double>(), 10.0);
  EXPECT_LT(nav["touchdown_velocity_error_mps"].get<double>(), 0.3);
  EXPECT_LT(s["touchdown"]["position_error_m"].get<double>(), 10.0);
  // sensors/trn.csv: one row per frame.
  std::ifstream csv(dir / "sensors" / "trn.csv");
  long frames = -1;
  while (std::getline(csv, row)) ++frames;
  EXPECT_GE(frames, trn["accepted"].get<long>());
}

// The same loop on the sliding-window smoother
// (closed_loop_lsam_trn_smoother.yaml), the EKF beside it on the same
// measurements: the smoother takes the fixes and lands within metres (measured
// 1.6 m navigation, 1.0 m landing error, 29 of 29 fixes accepted); the EKF is
// offered every fix too.
TEST(ClosedLoopTrn, SmootherLandsOnTheFixesWithTheEkfBeside) {
  const fs::path dir = testing::MakeTempDir("closed_loop_trn_smoother");
  const std::string scenario =
      (testing::SourceDir() / "data/scenarios/closed_loop_lsam_trn_smoother.yaml").string();
  const auto r =
      testing::RunCli("run " + scenario + " --out " + dir.string() + " --no-plots --progress-s 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(dir / "summary.json"));
  EXPECT_EQ(s["outcome"], "landed") << s["reason"];
  const nlohmann::json& nav = s["nav"];
  EXPECT_EQ(nav["estimator"], "smoother");
  ASSERT_TRUE(nav["updates"].contains("trn")) << nav.dump();
  const nlohmann::json& trn = nav["updates"]["trn"];
  EXPECT_GE(trn["accepted"].get<long>(), 20);
  EXPECT_LT(nav["touchdown_position_error_m"].get<double>(), 10.0);
  EXPECT_LT(nav["touchdown_velocity_error_mps"].get<double>(), 0.3);
  EXPECT_LT(s["touchdown"]["position_error_m"].get<double>(), 10.0);
  ASSERT_TRUE(nav.contains("baseline"));
  const nlohmann::json& b = nav["baseline"];
  EXPECT_EQ(b["estimator"], "ekf");
  ASSERT_TRUE(b["updates"].contains("trn"));
  auto offered = [](const nlohmann::json& c) {
    return c["accepted"].get<long>() + c["rejected"].get<long>() + c["invalid"].get<long>();
  };
  EXPECT_EQ(offered(b["updates"]["trn"]), offered(trn));
  EXPECT_TRUE(fs::exists(dir / "nav" / "baseline_estimate.csv"));
}

// Run 73 of the smoother's campaign (`trnsim mc-worker`, the command a
// campaign runs for each run). With the gravity error a white noise, its
// estimate reached the first frame about 530 m off under a claimed 100 m:
// the registration published the true matches as outside_prior and the
// filter was reset to them. With the gravity error a state, the estimate
// arrives within its covariance: every fix is taken at the first frame,
// none lies outside the prior, no reset, and the run lands within 10 m
// (measured 1.9 m). The reset and the outside_prior fixes are tested on
// their own (NavEkf/NavSmoother.AnOverconfidentEstimateIsResetToAgreeingFixes,
// Registration.FixOutsideThePriorIsKeptAndFlaggedWhenAsked).
TEST(ClosedLoopTrn, RunOnceOffBeyondItsCovarianceNowTakesEveryFix) {
  const fs::path dir = testing::MakeTempDir("closed_loop_trn_run73");
  const std::string scenario =
      (testing::SourceDir() / "data/scenarios/closed_loop_lsam_trn_smoother.yaml").string();
  const auto r = testing::RunCli("mc-worker " + scenario + " --run 73 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(dir / "summary.json"));
  EXPECT_EQ(s["outcome"], "landed") << s["reason"];
  EXPECT_LT(s["touchdown"]["position_error_m"].get<double>(), 10.0);
  const nlohmann::json& u = s["nav"]["updates"];
  EXPECT_FALSE(u.contains("reset")) << u.dump();
  EXPECT_GE(u["trn"]["accepted"].get<long>(), 25);
  EXPECT_EQ(u["trn"]["rejected"].get<long>(), 0);
  std::ifstream csv(dir / "sensors" / "trn.csv");
  std::string row;
  int outside = 0;
  while (std::getline(csv, row)) outside += row.find(",outside_prior,") != std::string::npos;
  EXPECT_EQ(outside, 0);
}

}  // namespace
}  // namespace trnsim
