// core/memory.h: the memory budget and its messages.
#include "core/memory.h"

#include <gtest/gtest.h>

#include <cstdlib>

namespace trnsim {
namespace {

TEST(Memory, FormatsBytesInBinaryUnits) {
  EXPECT_EQ(FormatBytes(17), "17 B");
  EXPECT_EQ(FormatBytes(4096), "4.0 KiB");
  EXPECT_EQ(FormatBytes(1.5 * 1024 * 1024 * 1024), "1.5 GiB");
  EXPECT_EQ(FormatBytes(4.0e12), "3.6 TiB");
}

TEST(Memory, TheEnvironmentLowersTheBudget) {
  ASSERT_EQ(setenv("TRNSIM_MEMORY_LIMIT_MB", "100", 1), 0);
  EXPECT_EQ(MemoryBudgetBytes(), 100.0 * 1024 * 1024);
  EXPECT_EQ(CheckMemoryBudget(99.0 * 1024 * 1024, "x"), "");
  EXPECT_EQ(CheckMemoryBudget(200.0 * 1024 * 1024, "a test buffer"),
            "needs 200.0 MiB of memory (a test buffer), more than the 100.0 MiB this machine "
            "allows (TRNSIM_MEMORY_LIMIT_MB lowers it)");
  ASSERT_EQ(unsetenv("TRNSIM_MEMORY_LIMIT_MB"), 0);
  EXPECT_GT(MemoryBudgetBytes(), 100.0 * 1024 * 1024);  // any machine that runs the tests
  EXPECT_NE(CheckMemoryBudget(1e30, "too much"), "");
}

}  // namespace
}  // namespace trnsim
