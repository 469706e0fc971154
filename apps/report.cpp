#include "apps/report.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "apps/mc_script.h"      // generated: kMcPlotsScript
#include "apps/report_script.h"  // generated: kReportPlotsScript
#include "core/errors.h"
#include "core/log.h"
#include "core/output.h"

extern char** environ;

namespace trnsim::apps {

namespace {

/// Removes the temporary script on every path out.
struct TempFile {
  std::filesystem::path path;
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};

/// Runs argv[0] (searched on PATH when it has no slash) and returns its exit
/// status; throws ReportError when it cannot start.
int RunProcess(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (rc != 0) {
    throw ReportError("cannot run the plot interpreter '" + args[0] + "' (" + std::strerror(rc) +
                      "); install python3-matplotlib or set TRNSIM_PLOT_PYTHON");
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw ReportError("waitpid failed for the plot script");
  }
  if (!WIFEXITED(status)) throw ReportError("the plot script was killed by a signal");
  return WEXITSTATUS(status);
}

}  // namespace

std::string PlotPython() {
  if (const char* env = std::getenv("TRNSIM_PLOT_PYTHON"); env != nullptr && *env != '\0') {
    return env;
  }
  return TRNSIM_PLOT_PYTHON;
}

namespace {

// Writes `script_text` (embedded in the binary, so plots work from any folder) to a
// temporary file and runs it on `dir` with the plot interpreter. The script
// exits 2 for a malformed folder and 3 without numpy/matplotlib.
void RunPlotScript(const char* script_text, const std::string& stem,
                   const std::filesystem::path& dir, const std::string& what) {
  static std::atomic<int> counter{0};
  TempFile script{
      std::filesystem::temp_directory_path() /
      (stem + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".py")};
  WriteFileAtomically(script.path, script_text);
  const std::string python = PlotPython();
  spdlog::info("{}: plotting {} with {}", stem, dir.string(), python);
  const int code = RunProcess({python, script.path.string(), dir.string()});
  switch (code) {
    case 0:
      spdlog::info("plots written to {}", (dir / "plots").string());
      return;
    case 2:
      throw DataError(dir, "malformed " + what + " (see the message above)");
    case 3:
    case 127:
      throw ReportError("the plot interpreter '" + python +
                        "' lacks numpy/matplotlib; install python3-matplotlib or set "
                        "TRNSIM_PLOT_PYTHON");
    default:
      throw ReportError("the plot script for the " + what + " failed with exit code " +
                        std::to_string(code));
  }
}

}  // namespace

void WriteReport(const std::filesystem::path& run_dir) {
  if (!std::filesystem::is_directory(run_dir)) {
    throw DataError(run_dir, "not a directory (expected a trnsim run directory)");
  }
  if (!std::filesystem::exists(run_dir / "trajectory.csv")) {
    throw DataError(run_dir, "no trajectory.csv here (expected a trnsim run directory)");
  }
  RunPlotScript(kReportPlotsScript, "trnsim_report", run_dir, "run directory");
}

void WriteCampaignPlots(const std::filesystem::path& campaign_dir) {
  if (!std::filesystem::exists(campaign_dir / "runs.csv")) {
    throw DataError(campaign_dir, "no runs.csv here (expected an aggregated trnsim mc folder)");
  }
  RunPlotScript(kMcPlotsScript, "trnsim_mc_plots", campaign_dir, "campaign folder");
}

}  // namespace trnsim::apps
