// The frame.json of a `trnsim lidar` frame folder -> ParseHdaFrameJson
// (`trnsim hda --frames`; its cloud is fuzz_pcd's input).
#include <cmath>

#include "apps/hda_frame_json.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  trnsim::fuzz::QuietLogs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace trnsim;
  fuzz::ExpectOnlyTypedErrors([&] {
    const apps::HdaFrameJson f = apps::ParseHdaFrameJson(fuzz::AsText(data, size), "frame.json");
    TRNSIM_DEMAND(DescribePoseProblem(f.X_MS).empty());
    if (f.site_deg) TRNSIM_DEMAND(std::abs((*f.site_deg)(0)) <= 90.0);
  });
  return 0;
}
