#include "tests/test_util.h"

#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <utility>
#include <vector>

namespace trnsim::testing {

namespace {

// The folders MakeTempDir made, each with the test that made it (empty for
// a suite's or the program's own). A test's folders go when it ends without
// failing, the others when the whole program passes: a descent's outputs are
// tens of megabytes, and hundreds of tests, twice over in CI (release and
// sanitizers), would fill a small disk. A failing test's folders stay, to be
// looked at; TRNSIM_KEEP_TEST_OUTPUT=1 keeps them all.
class TempDirCleaner : public ::testing::EmptyTestEventListener {
 public:
  void Add(std::filesystem::path dir, std::string test) {
    const std::lock_guard lock(mutex_);
    dirs_.emplace_back(std::move(dir), std::move(test));
  }

  void OnTestEnd(const ::testing::TestInfo& info) override {
    if (info.result()->Failed()) return;
    RemoveWhere(FullName(info));
  }
  void OnTestProgramEnd(const ::testing::UnitTest& unit) override {
    if (!unit.Passed()) return;
    RemoveWhere("");
  }

  static std::string FullName(const ::testing::TestInfo& info) {
    return std::string(info.test_suite_name()) + "." + info.name();
  }

 private:
  void RemoveWhere(const std::string& test) {
    const char* keep = std::getenv("TRNSIM_KEEP_TEST_OUTPUT");
    if (keep && std::string(keep) == "1") return;
    const std::lock_guard lock(mutex_);
    std::erase_if(dirs_, [&](const auto& entry) {
      if (entry.second != test) return false;
      std::error_code ec;
      std::filesystem::remove_all(entry.first, ec);
      return true;
    });
  }

  std::mutex mutex_;
  std::vector<std::pair<std::filesystem::path, std::string>> dirs_;
};

TempDirCleaner& Cleaner() {
  // Owned by GoogleTest's listener list once appended (deleted with it).
  static TempDirCleaner* cleaner = [] {
    auto* c = new TempDirCleaner;
    ::testing::UnitTest::GetInstance()->listeners().Append(c);
    return c;
  }();
  return *cleaner;
}

// Registered before main, so that a folder made in a suite's set-up is seen
// by a listener already in place.
[[maybe_unused]] const bool kCleanerRegistered = (Cleaner(), true);

}  // namespace

double CalcCorrelation(const std::vector<double>& a, const std::vector<double>& b) {
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(a.size());
  mb /= static_cast<double>(b.size());
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

std::filesystem::path SharedDataDir() { return TRNSIM_SHARED_DATA_DIR; }
std::filesystem::path SourceDir() { return TRNSIM_SOURCE_DIR; }

std::filesystem::path MakeTempDir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string leaf = name;
  if (info) leaf = std::string(info->test_suite_name()) + "_" + info->name() + "_" + name;
  const auto dir = std::filesystem::temp_directory_path() / "trnsim_tests" / leaf;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Cleaner().Add(dir, info ? TempDirCleaner::FullName(*info) : std::string());
  return dir;
}

std::filesystem::path MakeProgramTempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "trnsim_tests" /
                   (name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Cleaner().Add(dir, std::string());
  return dir;
}

CliResult RunCli(const std::string& args) {
#ifdef TRNSIM_CLI
  const std::string cmd = std::string("'") + TRNSIM_CLI + "' " + args + " 2>&1";
#else
  const std::string cmd = "trnsim " + args + " 2>&1";
#endif
  CliResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace trnsim::testing
