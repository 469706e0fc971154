// A camera frame's JSON sidecar -> ReadFrameSidecar (`trnsim trn fix
// --frame`); a sidecar that loads gives a ray through its centre pixel.
#include <cmath>

#include "fuzz/fuzz_util.h"
#include "fuzz/fuzz_util_files.h"
#include "trn/position_fix.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  trnsim::fuzz::QuietLogs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace trnsim;
  fuzz::WithTempFile("frame.json", data, size, [](const std::filesystem::path& path) {
    fuzz::ExpectOnlyTypedErrors([&] {
      const trn::FrameSidecar f = trn::ReadFrameSidecar(path);
      (void)f.camera.CalcRay_C(Eigen::Vector2d(0.5 * f.camera.width, 0.5 * f.camera.height));
    });
  });
  return 0;
}
