// Binary PLY bytes -> PointCloudFile.
#include "fuzz/fuzz_util.h"
#include "sensors/point_cloud_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace trnsim;
  fuzz::ExpectOnlyTypedErrors([&] {
    const PointCloudFile pc = ParsePly(fuzz::AsText(data, size), "fuzz.ply");
    for (const auto& p : pc.points) TRNSIM_DEMAND(p.size() == pc.fields.size());
  });
  return 0;
}
