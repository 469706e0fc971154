// Regression: every shipped scenario, flown with perfect navigation, gives
// the same bytes as the recorded reference (SHA-256 of summary.json,
// trajectory.csv, events.json and every sensor CSV, in tests/sim/golden/).
// The digests belong to this compiler and these flags (Release); after an
// intended change of the results, regenerate them with
//   scripts/update-golden.sh build/release/apps/trnsim
// and say in the commit why the numbers moved.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>

#include "core/output.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

void ExpectGolden(const std::string& name, const std::string& scenario_arg) {
#ifndef TRNSIM_GOLDEN_BUILD
  GTEST_SKIP() << "the golden digests are recorded for the Release build only";
#endif
  const fs::path dir = testing::MakeTempDir("golden_" + name);
  const auto r = testing::RunCli("run " + scenario_arg + " --out " + dir.string() +
                                 " --no-plots --progress-s 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // summary.json names data files by absolute path: the shared data folder is
  // written as <shared-data> so that the digest does not depend on where the
  // checkout lies (scripts/update-golden.sh does the same).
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
}

std::string Scenario(const std::string& file) {
  return (testing::SourceDir() / "data/scenarios" / file).string();
}

TEST(Golden, EmbeddedNominal) { ExpectGolden("embedded", ""); }
TEST(Golden, NominalLsam) { ExpectGolden("nominal_lsam", Scenario("nominal_lsam.yaml")); }
TEST(Golden, NominalRobotic) { ExpectGolden("nominal_robotic", Scenario("nominal_robotic.yaml")); }
TEST(Golden, NominalLsamSensors) {
  ExpectGolden("nominal_lsam_sensors", Scenario("nominal_lsam_sensors.yaml"));
}
TEST(Golden, NominalLsamLola) {
  TRNSIM_REQUIRE_SHARED_DATA("LDEM_4.LBL");
  TRNSIM_REQUIRE_SHARED_DATA("LP165P.cof");
  ExpectGolden("nominal_lsam_lola", Scenario("nominal_lsam_lola.yaml"));
}

}  // namespace
}  // namespace trnsim
