#include "tests/test_util.h"

#include <sys/wait.h>
#include <array>
#include <cstdio>

namespace trnsim::testing {

std::filesystem::path SharedDataDir() { return TRNSIM_SHARED_DATA_DIR; }
std::filesystem::path SourceDir() { return TRNSIM_SOURCE_DIR; }

std::filesystem::path MakeTempDir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string leaf = name;
  if (info) leaf = std::string(info->test_suite_name()) + "_" + info->name() + "_" + name;
  const auto dir = std::filesystem::temp_directory_path() / "trnsim_tests" / leaf;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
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
