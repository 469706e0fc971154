#include "core/memory.h"

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>

namespace trnsim {
namespace {

double MachineBudgetBytes() {
  double budget = std::numeric_limits<double>::infinity();
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page_size > 0) budget = static_cast<double>(pages) * page_size;
  std::ifstream cgroup("/sys/fs/cgroup/memory.max");
  std::string text;
  if (cgroup >> text && text != "max") {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end != text.c_str() && v > 0) budget = std::min(budget, v);
  }
  for (int resource : {RLIMIT_AS, RLIMIT_DATA}) {
    rlimit lim{};
    if (getrlimit(resource, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY) {
      budget = std::min(budget, static_cast<double>(lim.rlim_cur));
    }
  }
  return budget;
}

}  // namespace

double MemoryBudgetBytes() {
  static const double machine = MachineBudgetBytes();
  double budget = machine;
  if (const char* env = std::getenv("TRNSIM_MEMORY_LIMIT_MB")) {
    char* end = nullptr;
    const double mb = std::strtod(env, &end);
    if (end != env && mb > 0) budget = std::min(budget, mb * 1024.0 * 1024.0);
  }
  return budget;
}

std::string FormatBytes(double bytes) {
  static const char* kUnits[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 6) {
    bytes /= 1024.0;
    ++u;
  }
  return u == 0 ? fmt::format("{:.0f} B", bytes) : fmt::format("{:.1f} {}", bytes, kUnits[u]);
}

std::string CheckMemoryBudget(double bytes, const std::string& what) {
  const double budget = MemoryBudgetBytes();
  if (!(bytes > budget)) return {};
  return fmt::format(
      "needs {} of memory ({}), more than the {} this machine allows (TRNSIM_MEMORY_LIMIT_MB "
      "lowers it)",
      FormatBytes(bytes), what, FormatBytes(budget));
}

}  // namespace trnsim
