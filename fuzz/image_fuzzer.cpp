// Image bytes -> LoadGrayImage (OpenCV's decoders: PNG, TIFF, PGM...; the
// size is checked from the header through GDAL first), the input of
// `trnsim trn register` and `trnsim trn fix --image`. The decoders are
// Debian's libraries, uninstrumented; what counts is what reaches ours.
#include "fuzz/fuzz_util.h"
#include "fuzz/fuzz_util_files.h"
#include "trn/registration.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  trnsim::fuzz::QuietLogs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace trnsim;
  fuzz::WithTempFile("image", data, size, [](const std::filesystem::path& path) {
    fuzz::ExpectOnlyTypedErrors([&] {
      const trn::GrayImage g = trn::LoadGrayImage(path);
      TRNSIM_DEMAND(g.pixels.size() == static_cast<size_t>(g.width) * g.height);
    });
  });
  return 0;
}
