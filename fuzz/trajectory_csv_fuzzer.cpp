// The trajectory.csv that `trnsim render --scenario` reads back.
#include <cmath>

#include "apps/csv_readers.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace trnsim;
  fuzz::ExpectOnlyTypedErrors([&] {
    const auto rows = apps::ParseTrajectoryCsv(fuzz::AsText(data, size), "trajectory.csv");
    TRNSIM_DEMAND(rows.size() >= 2);
    for (const auto& r : rows) TRNSIM_DEMAND(std::isfinite(r.t_s) && r.p_L.allFinite());
  });
  return 0;
}
