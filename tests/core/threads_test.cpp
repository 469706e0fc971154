#include "core/threads.h"

#include <gtest/gtest.h>
#include <sched.h>

#include <cstdlib>
#include <string>

namespace trnsim {
namespace {

// Restores TRNSIM_THREADS as it was.
class ThreadsEnv {
 public:
  ThreadsEnv() {
    if (const char* v = std::getenv("TRNSIM_THREADS")) {
      had_ = true;
      old_ = v;
    }
  }
  ~ThreadsEnv() {
    if (had_) {
      setenv("TRNSIM_THREADS", old_.c_str(), 1);
    } else {
      unsetenv("TRNSIM_THREADS");
    }
  }

 private:
  bool had_ = false;
  std::string old_;
};

int AffinityCount() {
  cpu_set_t set;
  CPU_ZERO(&set);
  EXPECT_EQ(sched_getaffinity(0, sizeof(set), &set), 0);
  return CPU_COUNT(&set);
}

TEST(AvailableThreads, EnvironmentFixesTheCount) {
  ThreadsEnv restore;
  setenv("TRNSIM_THREADS", "3", 1);
  EXPECT_EQ(CalcAvailableThreads(), 3);
  setenv("TRNSIM_THREADS", "1", 1);
  EXPECT_EQ(CalcAvailableThreads(), 1);
}

TEST(AvailableThreads, BadValuesFallBackToTheAffinityMask) {
  ThreadsEnv restore;
  for (const char* bad : {"0", "-2", "two", "4x", ""}) {
    setenv("TRNSIM_THREADS", bad, 1);
    EXPECT_EQ(CalcAvailableThreads(), AffinityCount()) << "TRNSIM_THREADS=" << bad;
  }
  unsetenv("TRNSIM_THREADS");
  EXPECT_EQ(CalcAvailableThreads(), AffinityCount());
  EXPECT_GE(CalcAvailableThreads(), 1);
}

}  // namespace
}  // namespace trnsim
