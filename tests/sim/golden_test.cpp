// Regression and replay, from one run of each shipped scenario (perfect
// navigation):
// - golden: the run gives the same bytes as the recorded reference (SHA-256
//   of summary.json, trajectory.csv, events.json and every sensor CSV, in
//   tests/sim/golden/). The digests belong to this compiler and these flags
//   (Release); after an intended change of the results, regenerate them with
//     scripts/update-golden.sh build/release/apps/trnsim
//   and say in the commit why the numbers moved.
// - replay: `trnsim run DIR/config.resolved.yaml` reproduces summary.json,
//   trajectory.csv, events.json and every sensor CSV byte for byte.
// Slow (two descents per scenario): labelled e2e.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <set>
#include <string>

#include "core/output.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

std::set<std::string> SensorCsvs(const fs::path& run_dir) {
  std::set<std::string> names;
  if (!fs::exists(run_dir / "sensors")) return names;
  for (const auto& e : fs::directory_iterator(run_dir / "sensors")) {
    if (e.path().extension() == ".csv") names.insert(e.path().filename().string());
  }
  return names;
}

// The outputs of the run in `dir` against tests/sim/golden/<name>.sha256.
// Rewrites dir/summary.json: it names data files by absolute path, and the
// shared data folder is written as <shared-data> so that the digest does not
// depend on where the checkout lies (scripts/update-golden.sh does the same).
void ExpectGoldenDigests(const fs::path& dir, const std::string& name) {
#ifndef TRNSIM_GOLDEN_BUILD
  (void)dir;
  (void)name;
  std::cout << "golden digests not checked: they are recorded for the Release build only\n";
#else
  {
    std::string text = ReadTextFile(dir / "summary.json");
    const std::string shared = testing::SharedDataDir().string();
    for (size_t p = text.find(shared); p != std::string::npos; p = text.find(shared, p)) {
      text.replace(p, shared.size(), "<shared-data>");
    }
    WriteFileAtomically(dir / "summary.json", text);
  }
  const fs::path golden = testing::SourceDir() / "tests/sim/golden" / (name + ".sha256");
  ASSERT_TRUE(fs::exists(golden)) << golden;
  const std::string cmd = "cd '" + dir.string() + "' && sha256sum --quiet -c '" + golden.string() +
                          "' > check.txt 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << name << ": outputs differ from the recorded digests:\n"
                   << [&] {
                        std::ifstream in(dir / "check.txt");
                        return std::string(std::istreambuf_iterator<char>(in), {});
                      }();
#endif
}

// The replay in `second` of the run in `first`: the same bytes.
void ExpectSameOutputs(const fs::path& first, const fs::path& second, const std::string& name) {
  for (const char* file : {"summary.json", "trajectory.csv", "events.json"}) {
    EXPECT_EQ(ReadTextFile(first / file), ReadTextFile(second / file)) << name << ": " << file;
  }
  const std::set<std::string> csvs = SensorCsvs(first);
  EXPECT_EQ(csvs, SensorCsvs(second)) << name;
  for (const std::string& csv : csvs) {
    EXPECT_EQ(ReadTextFile(first / "sensors" / csv), ReadTextFile(second / "sensors" / csv))
        << name << ": sensors/" << csv;
  }
  // The replay resolves to the same configuration (its first line names the source).
  auto body = [](const std::string& text) { return text.substr(text.find('\n') + 1); };
  EXPECT_EQ(body(ReadTextFile(first / "config.resolved.yaml")),
            body(ReadTextFile(second / "config.resolved.yaml")))
      << name;
}

// Runs the shipped scenario `name`, replays its resolved config from another
// folder (so that no path may stay relative to the first), compares the two,
// then checks the first run's digests. `has_reference`: whether summary.json
// compares the run with reference values (only scenarios with a `reference:`
// block do).
void ExpectGoldenAndReplay(const std::string& name, bool has_reference) {
  const fs::path dir = testing::MakeTempDir("golden_" + name);
  const fs::path first = dir / "first", second = dir / "second";
  const std::string scenario =
      (testing::SourceDir() / "data/scenarios" / (name + ".yaml")).string();
  const testing::CliResult a =
      testing::RunCli("run " + scenario + " --no-plots --progress-s 0 --out " + first.string());
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const nlohmann::json summary = nlohmann::json::parse(ReadTextFile(first / "summary.json"));
  EXPECT_EQ(summary.contains("reference"), has_reference) << name;
  if (has_reference) {
    EXPECT_EQ(summary["reference"]["landed_mass_kg"].get<double>(), 27155.0);
    EXPECT_LT(std::abs(summary["reference"]["landed_mass_error_percent"].get<double>()), 5.0);
  }
  const testing::CliResult b =
      testing::RunCli("run " + (first / "config.resolved.yaml").string() +
                      " --no-plots --progress-s 0 --out " + second.string());
  ASSERT_EQ(b.exit_code, 0) << b.output;
  ExpectSameOutputs(first, second, name);
  ExpectGoldenDigests(first, name);
}

TEST(GoldenAndReplay, NominalLsam) { ExpectGoldenAndReplay("nominal_lsam", true); }

TEST(GoldenAndReplay, NominalRobotic) { ExpectGoldenAndReplay("nominal_robotic", false); }

TEST(GoldenAndReplay, NominalLsamSensors) { ExpectGoldenAndReplay("nominal_lsam_sensors", true); }

TEST(GoldenAndReplay, NominalLsamLola) {
  TRNSIM_REQUIRE_SHARED_DATA("LDEM_4.LBL");
  TRNSIM_REQUIRE_SHARED_DATA("LP165P.cof");
  ExpectGoldenAndReplay("nominal_lsam_lola", true);
}

TEST(GoldenAndReplay, EmbeddedNominal) {
  // `trnsim run` with no scenario writes ./run-nominal/ in the current folder.
  const fs::path dir = testing::MakeTempDir("golden_embedded");
  const testing::CliResult a = testing::RunCli("--help >/dev/null; cd '" + dir.string() +
                                               "' && '" TRNSIM_CLI_PATH "' run --no-plots");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const fs::path first = dir / "run-nominal";
  const testing::CliResult b = testing::RunCli("run " + (first / "config.resolved.yaml").string() +
                                               " --no-plots --out " + (dir / "second").string());
  ASSERT_EQ(b.exit_code, 0) << b.output;
  ExpectSameOutputs(first, dir / "second", "embedded");
  ExpectGoldenDigests(first, "embedded");
}

}  // namespace
}  // namespace trnsim
