// Streaming recorder: a run writes its camera frames as it takes them, so its
// peak memory does not grow with the number of frames. Two runs of the same
// scenario, one taking ten times the frames of the other (>= 500), are
// compared by the peak resident set size of the trnsim process.

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include "core/output.h"
#include "tests/test_util.h"

namespace trnsim {
namespace {

namespace fs = std::filesystem;

struct ChildRun {
  int exit_code = -1;
  long max_rss_kb = 0;
};

ChildRun RunAndMeasure(const std::vector<std::string>& args, const fs::path& log) {
  ChildRun r;
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    std::vector<char*> argv;
    static std::string cli = TRNSIM_CLI_PATH;
    argv.push_back(cli.data());
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(cli.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  if (wait4(pid, &status, 0, &usage) == pid && WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
    r.max_rss_kb = usage.ru_maxrss;
  }
  return r;
}

fs::path WriteScenario(const fs::path& dir, double rate_hz) {
  std::string cam = ReadTextFile(testing::SourceDir() / "data/sensors/nav_camera.yaml");
  auto replace = [&](const std::string& from, const std::string& to) {
    const size_t p = cam.find(from);
    EXPECT_NE(p, std::string::npos) << from;
    if (p != std::string::npos) cam.replace(p, from.size(), to);
  };
  replace("width: 512", "width: 160");
  replace("height: 512", "height: 160");
  WriteFileAtomically(dir / "cam.yaml", cam);
  std::string sc = ReadTextFile(testing::SourceDir() / "data/scenarios/nominal_lsam.yaml");
  const std::string veh = "../vehicles/lsam.yaml";
  sc.replace(sc.find(veh), veh.size(), (testing::SourceDir() / "data/vehicles/lsam.yaml").string());
  // Over the 30 m layer alone: the recorder is under test, not the world's
  // rings (which would take each frame's time several times over).
  const size_t d0 = sc.find("    - detail:\n"), d1 = sc.find("\norbit:");
  EXPECT_NE(d0, std::string::npos);
  EXPECT_NE(d1, std::string::npos);
  if (d0 != std::string::npos && d1 != std::string::npos && d1 > d0) sc.erase(d0, d1 + 1 - d0);
  const size_t s = sc.find("sensors:");
  EXPECT_NE(s, std::string::npos);
  sc.insert(s + std::string("sensors:\n").size(),
            "  cam: {type: camera, camera: " + (dir / "cam.yaml").string() +
                ", rate_hz: " + std::to_string(rate_hz) +
                ", phases: [approach, vertical_descent], max_height_m: 2000}\n");
  const fs::path p = dir / "scenario.yaml";
  WriteFileAtomically(p, sc);
  return p;
}

TEST(StreamingRecorder, PeakMemoryIsFlatInTheNumberOfFrames) {
  const fs::path dir = testing::MakeTempDir("streaming");
  fs::create_directories(dir / "few");
  fs::create_directories(dir / "many");
  const ChildRun few = RunAndMeasure({"run", WriteScenario(dir / "few", 0.6).string(), "--out",
                                      (dir / "few" / "run").string(), "--no-plots"},
                                     dir / "few.log");
  const ChildRun many = RunAndMeasure({"run", WriteScenario(dir / "many", 6.0).string(), "--out",
                                       (dir / "many" / "run").string(), "--no-plots"},
                                      dir / "many.log");
  ASSERT_EQ(few.exit_code, 0) << ReadTextFile(dir / "few.log");
  ASSERT_EQ(many.exit_code, 0) << ReadTextFile(dir / "many.log");
  auto frames = [](const fs::path& run) {
    const std::string csv = ReadTextFile(run / "sensors" / "cam.csv");
    return static_cast<long>(std::count(csv.begin(), csv.end(), '\n')) - 1;
  };
  const long n_few = frames(dir / "few" / "run");
  const long n_many = frames(dir / "many" / "run");
  ASSERT_GE(n_many, 500);
  ASSERT_GE(n_many, 9 * n_few);
  // Held in memory, each 160x160 frame (image, depth, raw signal) would take
  // at least 160*160*(4+4) bytes = 200 KiB: (n_many - n_few) of them ~ 90 MiB.
  const double held_kb = (n_many - n_few) * 160.0 * 160.0 * 8.0 / 1024.0;
  const double grew_kb = static_cast<double>(many.max_rss_kb - few.max_rss_kb);
  EXPECT_LT(grew_kb, 0.2 * held_kb) << "peak RSS " << few.max_rss_kb << " kB with " << n_few
                                    << " frames, " << many.max_rss_kb << " kB with " << n_many;
  std::ofstream(dir / "measured.txt")
      << n_few << " " << few.max_rss_kb << " " << n_many << " " << many.max_rss_kb << "\n";
  RecordProperty("rss_few_kb", std::to_string(few.max_rss_kb));
  RecordProperty("rss_many_kb", std::to_string(many.max_rss_kb));
}

}  // namespace
}  // namespace trnsim
