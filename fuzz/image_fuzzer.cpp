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
  const auto path = fuzz::TempPath("image");
  fuzz::WriteBytes(path, data, size);
  fuzz::ExpectOnlyTypedErrors([&] {
    const trn::GrayImage g = trn::LoadGrayImage(path);
    TRNSIM_DEMAND(g.pixels.size() == static_cast<size_t>(g.width) * g.height);
  });
  std::error_code ec;
  std::filesystem::remove(path, ec);
  return 0;
}
