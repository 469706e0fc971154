// trnsim mc through the CLI: threads, resume after SIGKILL, shards and merge,
// MPI ranks, plots and bad input. Every campaign flies data/scenarios/mc_lsam.yaml.

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <thread>

#include "core/output.h"
#include "tests/test_util.h"

extern char** environ;

namespace trnsim {
namespace {

namespace fs = std::filesystem;

constexpr int kRuns = 6;

std::string McScenario() { return (testing::SourceDir() / "data/scenarios/mc_lsam.yaml").string(); }

std::string RunName(int i) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "run_%05d", i);
  return buf;
}

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

// The reference: the uninterrupted campaign on one thread, with plots, flown
// once per process (CTest runs this file's tests in one process:
// tests/sim/CMakeLists.txt, ONE_PROCESS).
const fs::path& Reference() {
  static const fs::path dir = [] {
    const fs::path d = testing::MakeProgramTempDir("mc_reference");
    const testing::CliResult r =
        testing::RunCli("mc " + McScenario() + " --runs " + std::to_string(kRuns) + " --out " +
                        Quote(d) + " --threads 1");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return d;
  }();
  return dir;
}

// Every file of every run but the logs (whose lines carry wall-clock times).
void ExpectSameRuns(const fs::path& a, const fs::path& b) {
  for (int i = 0; i < kRuns; ++i) {
    const fs::path ra = a / "runs" / RunName(i);
    const fs::path rb = b / "runs" / RunName(i);
    ASSERT_TRUE(fs::is_directory(rb)) << rb;
    int files = 0;
    for (const auto& e : fs::recursive_directory_iterator(ra)) {
      if (!e.is_regular_file()) continue;
      const std::string name = e.path().filename().string();
      if (name == "run.log" || name == "worker.log") continue;
      const fs::path rel = fs::relative(e.path(), ra);
      ASSERT_TRUE(fs::exists(rb / rel)) << rb / rel;
      EXPECT_EQ(ReadTextFile(e.path()), ReadTextFile(rb / rel)) << rel;
      ++files;
    }
    EXPECT_GE(files, 6);
  }
}

void ExpectSameAggregate(const fs::path& a, const fs::path& b) {
  EXPECT_EQ(ReadTextFile(a / "runs.csv"), ReadTextFile(b / "runs.csv"));
  EXPECT_EQ(ReadTextFile(a / "mc_summary.json"), ReadTextFile(b / "mc_summary.json"));
}

TEST(McCli, CampaignWritesRunsSummaryAndPlots) {
  const fs::path ref = Reference();
  ASSERT_TRUE(fs::exists(ref / "runs.csv"));
  const std::string csv = ReadTextFile(ref / "runs.csv");
  std::istringstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("run,seed,outcome,touchdown_e_m,touchdown_n_m,position_error_m,"
                         "vertical_speed_mps,horizontal_speed_mps,propellant_used_kg,nav_nees_mean,"
                         "nav_position_error_m,nav_velocity_error_mps,baseline_nav_nees_mean,"
                         "baseline_nav_position_error_m,baseline_nav_velocity_error_mps,"
                         "orbit.altitude_m,",
                         0),
            0u)
      << header;
  int rows = 0;
  for (std::string line; std::getline(in, line);) {
    EXPECT_EQ(line.rfind(std::to_string(rows) + ",1,", 0), 0u) << line;
    ++rows;
  }
  EXPECT_EQ(rows, kRuns);
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(ref / "mc_summary.json"));
  EXPECT_EQ(s["runs"], kRuns);
  EXPECT_EQ(s["landed"], kRuns);  // the nominal dispersions land every run
  EXPECT_EQ(s["landing_error"]["position_error_m"]["count"], kRuns);
  EXPECT_TRUE(s["landing_error"]["ellipse_3sigma"]["semi_major_m"].is_number());
  EXPECT_GT(s["propellant"]["margin_kg"]["min"].get<double>(), 0.0);
  EXPECT_GT(s["propellant"]["used_kg"]["sigma"].get<double>(), 0.0);  // the vehicle is dispersed
  EXPECT_EQ(s["nees"]["runs"], 0);                                    // perfect navigation
  EXPECT_GT(s["dispersions"]["vehicle.mass_kg"]["sigma"].get<double>(), 0.0);
  for (const char* p :
       {"landing_dispersion", "landing_error", "propellant", "touchdown_speeds", "nees"}) {
    EXPECT_TRUE(fs::exists(ref / "plots" / (std::string(p) + ".png"))) << p;
  }
  // Runs are normal run folders with their drawn values; no per-run plots.
  EXPECT_TRUE(fs::exists(ref / "runs/run_00000/summary.json"));
  EXPECT_TRUE(fs::exists(ref / "runs/run_00000/nav/estimate.csv"));
  EXPECT_FALSE(fs::exists(ref / "runs/run_00000/plots"));
  const nlohmann::json d =
      nlohmann::json::parse(ReadTextFile(ref / "runs/run_00002/dispersions.json"));
  EXPECT_EQ(d["run"], 2);
  EXPECT_TRUE(d["values"]["vehicle.mass_kg"].is_number());
}

TEST(McCli, ThreadsGiveTheSameBytes) {
  const fs::path dir = testing::MakeTempDir("t2");
  const testing::CliResult r =
      testing::RunCli("mc " + McScenario() + " --runs " + std::to_string(kRuns) + " --out " +
                      Quote(dir) + " --threads 2 --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("6/6 runs"), std::string::npos) << r.output;  // the progress bar
  ExpectSameAggregate(Reference(), dir);
  ExpectSameRuns(Reference(), dir);
  // Started again, it finds every run complete and flies none.
  const testing::CliResult again =
      testing::RunCli("mc " + McScenario() + " --runs " + std::to_string(kRuns) + " --out " +
                      Quote(dir) + " --no-plots");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("flew 0 runs"), std::string::npos) << again.output;
}

TEST(McCli, KilledCampaignResumesToTheSameResults) {
  const fs::path dir = testing::MakeTempDir("killed");
  const std::string cli = TRNSIM_CLI_PATH;
  const std::string scenario = McScenario();
  const std::string runs = std::to_string(kRuns);
  const std::string out = dir.string();
  std::vector<std::string> args = {cli,      "--log-level", "warn",         "mc", scenario,
                                   "--runs", runs,          "--out",        out,  "--threads",
                                   "1",      "--no-plots",  "--no-progress"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, cli.c_str(), nullptr, nullptr, argv.data(), environ), 0);
  // Kill it once two runs are complete (and before the last).
  bool killed = false;
  for (int k = 0; k < 6000 && !killed; ++k) {
    if (fs::is_directory(dir / "runs/run_00001")) {
      ASSERT_EQ(kill(pid, SIGKILL), 0);
      killed = true;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(killed);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the campaign ended before it was killed";
  EXPECT_FALSE(fs::exists(dir / "runs.csv"));
  EXPECT_FALSE(fs::exists(dir / "runs" / RunName(kRuns - 1)));
  const testing::CliResult r = testing::RunCli("mc " + scenario + " --runs " + runs + " --out " +
                                               Quote(dir) + " --threads 2 --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("already complete"), std::string::npos) << r.output;
  ExpectSameAggregate(Reference(), dir);
  ExpectSameRuns(Reference(), dir);
  for (const auto& e : fs::directory_iterator(dir / "runs")) {
    EXPECT_EQ(e.path().extension(), "") << "left over: " << e.path();
  }
}

TEST(McCli, ShardsMergeToTheSameResults) {
  const fs::path a = testing::MakeTempDir("shard1");
  const fs::path b = testing::MakeTempDir("shard2");
  const std::string base =
      "mc " + McScenario() + " --runs " + std::to_string(kRuns) + " --no-plots";
  const testing::CliResult r1 = testing::RunCli(base + " --shard 1/2 --out " + Quote(a));
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  EXPECT_NE(r1.output.find("mc merge"), std::string::npos) << r1.output;
  EXPECT_FALSE(fs::exists(a / "runs.csv"));
  const testing::CliResult early = testing::RunCli("mc merge " + Quote(a) + " --no-plots");
  EXPECT_EQ(early.exit_code, 2) << early.output;
  EXPECT_NE(early.output.find("3 of 6 runs are missing (1, 3, 5)"), std::string::npos)
      << early.output;
  const testing::CliResult r2 = testing::RunCli(base + " --shard 2/2 --out " + Quote(b));
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  const testing::CliResult m =
      testing::RunCli("mc merge " + Quote(a) + " " + Quote(b) + " --no-plots");
  ASSERT_EQ(m.exit_code, 0) << m.output;
  ExpectSameAggregate(Reference(), a);
  ExpectSameRuns(Reference(), a);
}

TEST(McCli, MpiRanksGiveTheSameBytes) {
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "mpirun is absent (install openmpi-bin); the MPI campaign is not tested";
  }
  const fs::path dir = testing::MakeTempDir("mpi");
  const std::string cmd =
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
      "OMPI_MCA_rmaps_base_oversubscribe=1 mpirun --allow-run-as-root "
      "--oversubscribe -n 2 '" +
      std::string(TRNSIM_CLI_PATH) + "' mc " + McScenario() + " --runs " + std::to_string(kRuns) +
      " --out " + Quote(dir) + " --no-plots 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buf[4096];
  size_t n = 0;
  while ((n = fread(buf, 1, sizeof(buf), pipe)) > 0) output.append(buf, n);
  const int status = pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << output;
  EXPECT_NE(output.find("2 MPI ranks"), std::string::npos) << output;
  ExpectSameAggregate(Reference(), dir);
  ExpectSameRuns(Reference(), dir);
}

TEST(McCli, BadDispersionsAreExitTwoNamingTheKey) {
  const fs::path dir = testing::MakeTempDir("bad");
  const std::string text = ReadTextFile(McScenario());
  const auto variant = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const size_t pos = t.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    t.replace(pos, from.size(), to);
    const size_t v = t.find("../vehicles/lsam.yaml");
    t.replace(v, std::string("../vehicles/lsam.yaml").size(),
              (testing::SourceDir() / "data/vehicles/lsam.yaml").string());
    const fs::path p = dir / "bad.yaml";
    WriteFileAtomically(p, t);
    return testing::RunCli("mc " + Quote(p) + " --runs 2 --out " + Quote(dir / "out") +
                           " --no-plots");
  };
  const testing::CliResult sigma = variant("sigma: 100}", "sigma: -100}");
  EXPECT_EQ(sigma.exit_code, 2) << sigma.output;
  EXPECT_NE(sigma.output.find("dispersions.vehicle.mass_kg.normal.sigma"), std::string::npos)
      << sigma.output;
  const testing::CliResult minmax = variant("min: 0.5, max: 2.0", "min: 2.5, max: 2.0");
  EXPECT_EQ(minmax.exit_code, 2) << minmax.output;
  EXPECT_NE(minmax.output.find("dispersions.sensors.altimeter.bias_sigma_m.uniform.max"),
            std::string::npos)
      << minmax.output;
  const testing::CliResult unknown = variant("vehicle.mass_kg:", "vehicle.dry_mass_kgs:");
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("vehicle.dry_mass_kgs"), std::string::npos) << unknown.output;
  const testing::CliResult absent = variant("site.lon_deg:", "nosite.lon_deg:");
  EXPECT_EQ(absent.exit_code, 2) << absent.output;
  EXPECT_NE(absent.output.find("dispersions.nosite.lon_deg"), std::string::npos) << absent.output;
  // A sensor key the sensor's loader rejects: found when the first run flies.
  const testing::CliResult sensor =
      variant("sensors.altimeter.bias_sigma_m:", "sensors.altimeter.bias_sigmaa_m:");
  EXPECT_EQ(sensor.exit_code, 2) << sensor.output;
  EXPECT_NE(sensor.output.find("bias_sigmaa_m"), std::string::npos) << sensor.output;
}

}  // namespace
}  // namespace trnsim
