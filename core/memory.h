#pragma once
// The memory a request may use, so that an input asking for more than the
// machine can give (a 10^6 x 10^6 DEM, a 100k x 100k camera) is refused up
// front with the figure it would need instead of ending in an out-of-memory
// kill.
//
// The budget is the smallest of the physical memory, the cgroup limit
// (/sys/fs/cgroup/memory.max) and the address-space and data-segment rlimits;
// the environment variable TRNSIM_MEMORY_LIMIT_MB, when set to a positive
// number, lowers it (tests and the fuzzers use it; a user may cap a run).

#include <cstdint>
#include <string>

namespace trnsim {

/// Bytes one request may allocate (see above); cached after the first call
/// except for the environment variable, which is read each time.
double MemoryBudgetBytes();

/// "12.3 GiB", "512 MiB", "4.0 KiB", "17 B".
std::string FormatBytes(double bytes);

/// Empty when `bytes` fits the budget; else "needs X of memory (WHAT), more
/// than the Y this machine allows (TRNSIM_MEMORY_LIMIT_MB lowers it)".
std::string CheckMemoryBudget(double bytes, const std::string& what);

}  // namespace trnsim
