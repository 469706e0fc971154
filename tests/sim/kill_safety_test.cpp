// Kill-safety of `trnsim run`: the run is killed with SIGKILL at seeded random
// moments, each time rerun into the same folder. After every kill no file
// under its final name may differ from an uninterrupted run's (a half-written
// file lives under NAME.partial), summary.json must be absent (it is written
// last), and the run that is finally let finish gives the same bytes as the
// uninterrupted run, with no .partial file left.

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/output.h"
#include "tests/test_util.h"

extern char** environ;

namespace trnsim {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kKills = 20;
constexpr uint32_t kSeed = 20261216;

// Every file under `dir` (relative path -> bytes), run.log aside (it holds wall times).
std::map<std::string, std::string> Files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dir).string();
    if (rel == "run.log" || rel == "run.log.partial") continue;
    out[rel] = ReadTextFile(e.path());
  }
  return out;
}

bool IsPartial(const std::string& rel) {
  return rel.size() > 8 && rel.compare(rel.size() - 8, 8, ".partial") == 0;
}

pid_t Spawn(const fs::path& scenario, const fs::path& out) {
  std::vector<std::string> args = {TRNSIM_CLI_PATH,   "--log-level", "off",        "run",
                                   scenario.string(), "--out",       out.string(), "--no-plots"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, TRNSIM_CLI_PATH, nullptr, nullptr, argv.data(), environ), 0);
  return pid;
}

TEST(KillSafety, KilledRunsLeaveNoCompleteLookingFileAndRerunGivesTheSameBytes) {
  const fs::path root = testing::MakeTempDir("kill_safety");
  // The nominal scenario with the sensors of nominal_lsam.yaml (CSV streams).
  const fs::path scenario = testing::SourceDir() / "data/scenarios/nominal_lsam.yaml";
  const fs::path ref = root / "reference";
  const auto t0 = Clock::now();
  int status = 0;
  const pid_t ref_pid = Spawn(scenario, ref);
  ASSERT_EQ(waitpid(ref_pid, &status, 0), ref_pid);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const double run_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::map<std::string, std::string> expected = Files(ref);
  ASSERT_TRUE(expected.count("summary.json"));
  ASSERT_TRUE(expected.count("trajectory.csv"));

  const fs::path dir = root / "killed";
  std::mt19937 rng(kSeed);
  // Kill moments over the first 90 % of an uninterrupted run (the start-up,
  // targeting, the flight and the writing of the outputs).
  std::uniform_real_distribution<double> moment(0.0, 0.9 * run_s);
  int killed = 0;
  bool completed = false;  // a run finished before its kill: the folder is complete
  for (int k = 0; k < kKills; ++k) {
    const double at_s = moment(rng);
    const pid_t pid = Spawn(scenario, dir);
    std::this_thread::sleep_for(std::chrono::duration<double>(at_s));
    kill(pid, SIGKILL);
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    if (!WIFSIGNALED(status)) {  // it finished first: nothing was cut short
      completed = true;
      continue;
    }
    ++killed;
    if (!fs::exists(dir)) continue;
    for (const auto& [rel, bytes] : Files(dir)) {
      if (IsPartial(rel)) continue;
      const auto it = expected.find(rel);
      ASSERT_NE(it, expected.end()) << "kill " << k << " at " << at_s << " s left " << rel;
      EXPECT_TRUE(it->second == bytes)
          << "kill " << k << " at " << at_s << " s: " << rel << " looks complete but differs";
    }
    // Until a run has finished, nothing marks the folder complete.
    if (!completed) {
      EXPECT_FALSE(fs::exists(dir / "summary.json")) << "kill " << k << " at " << at_s << " s";
    }
  }
  EXPECT_GE(killed, kKills / 2) << "most runs must be cut short to test anything";

  const pid_t pid = Spawn(scenario, dir);
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const std::map<std::string, std::string> got = Files(dir);
  for (const auto& [rel, bytes] : got) {
    EXPECT_FALSE(IsPartial(rel)) << "left over: " << rel;
    const auto it = expected.find(rel);
    if (it == expected.end()) {
      if (!IsPartial(rel)) ADD_FAILURE() << "unexpected " << rel;
      continue;
    }
    EXPECT_TRUE(it->second == bytes) << rel << " differs from the uninterrupted run";
  }
  for (const auto& [rel, bytes] : expected) EXPECT_TRUE(got.count(rel)) << "missing " << rel;
  EXPECT_TRUE(fs::exists(dir / "run.log"));
}

}  // namespace
}  // namespace trnsim
