// The CSV of `trnsim gravity --points`.
#include <cmath>

#include "apps/csv_readers.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace trnsim;
  fuzz::ExpectOnlyTypedErrors([&] {
    for (const auto& row : apps::ParseGravityPointsCsv(fuzz::AsText(data, size), "fuzz.csv")) {
      TRNSIM_DEMAND(row.p_MQ_M.allFinite() && row.N >= 0);
    }
  });
  return 0;
}
