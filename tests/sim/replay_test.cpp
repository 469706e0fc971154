// config.resolved.yaml is an exact replay: for every shipped scenario,
// `trnsim run DIR/config.resolved.yaml` reproduces summary.json,
// trajectory.csv, events.json and every sensor CSV byte for byte. Slow (two
// descents per scenario): labelled e2e.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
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

// Runs `scenario`, then its resolved config, and compares the outputs.
// `has_reference`: whether summary.json compares the run with reference values
// (only scenarios with a `reference:` block do).
void ExpectReplayIsExact(const std::string& scenario, const std::string& name, bool has_reference) {
  const fs::path dir = testing::MakeTempDir("replay_" + name);
  const fs::path first = dir / "first", second = dir / "second";
  const testing::CliResult a =
      testing::RunCli("run " + scenario + " --no-plots --out " + first.string());
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const nlohmann::json summary = nlohmann::json::parse(ReadTextFile(first / "summary.json"));
  EXPECT_EQ(summary.contains("reference"), has_reference) << name;
  if (has_reference) {
    EXPECT_EQ(summary["reference"]["landed_mass_kg"].get<double>(), 27155.0);
    EXPECT_LT(std::abs(summary["reference"]["landed_mass_error_percent"].get<double>()), 5.0);
  }
  // Replayed from another folder, so that no path may stay relative to the first.
  const testing::CliResult b = testing::RunCli("run " + (first / "config.resolved.yaml").string() +
                                               " --no-plots --out " + second.string());
  ASSERT_EQ(b.exit_code, 0) << b.output;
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

std::string Shipped(const std::string& file) {
  return (testing::SourceDir() / "data/scenarios" / file).string();
}

TEST(Replay, NominalLsam) {
  ExpectReplayIsExact(Shipped("nominal_lsam.yaml"), "nominal_lsam", true);
}

TEST(Replay, NominalRobotic) {
  ExpectReplayIsExact(Shipped("nominal_robotic.yaml"), "nominal_robotic", false);
}

TEST(Replay, NominalLsamSensors) {
  ExpectReplayIsExact(Shipped("nominal_lsam_sensors.yaml"), "nominal_lsam_sensors", true);
}

TEST(Replay, NominalLsamLola) {
  TRNSIM_REQUIRE_SHARED_DATA("LDEM_4.LBL");
  TRNSIM_REQUIRE_SHARED_DATA("LP165P.cof");
  ExpectReplayIsExact(Shipped("nominal_lsam_lola.yaml"), "nominal_lsam_lola", true);
}

TEST(Replay, EmbeddedNominal) {
  // `trnsim run` with no scenario writes ./run-nominal/ in the current folder.
  const fs::path dir = testing::MakeTempDir("replay_embedded");
  const testing::CliResult a = testing::RunCli("--help >/dev/null; cd '" + dir.string() +
                                               "' && '" TRNSIM_CLI_PATH "' run --no-plots");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const fs::path first = dir / "run-nominal";
  const testing::CliResult b = testing::RunCli("run " + (first / "config.resolved.yaml").string() +
                                               " --no-plots --out " + (dir / "second").string());
  ASSERT_EQ(b.exit_code, 0) << b.output;
  for (const char* file : {"summary.json", "trajectory.csv"}) {
    EXPECT_EQ(ReadTextFile(first / file), ReadTextFile(dir / "second" / file)) << file;
  }
}

}  // namespace
}  // namespace trnsim
