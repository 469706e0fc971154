// A DEM file through GDAL (GeoTIFF, PDS3 with an attached label, ISIS3):
// the bytes are written to a temporary file and read with ReadDem, then the
// raster is queried once. Every GDAL driver stays registered (destroying
// drivers breaks GDALOpenEx), so an input may also reach other formats'
// readers; those run uninstrumented, and what counts is what reaches ours.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "env/dem.h"
#include "fuzz/fuzz_util.h"

namespace {
std::filesystem::path TempPath() {
  const char* dir = std::getenv("TMPDIR");
  return std::filesystem::path(dir ? dir : "/tmp") /
         ("trnsim_fuzz_dem_" + std::to_string(getpid()) + ".img");
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  trnsim::fuzz::QuietLogs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace trnsim;
  const std::filesystem::path path = TempPath();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  fuzz::ExpectOnlyTypedErrors([&] {
    DemConfig cfg;
    cfg.path = path;
    const auto dem = LoadDem(cfg);
    const GeoBox b = dem->bounds();
    (void)dem->CalcHeight(0.5 * (b.lat_min_rad + b.lat_max_rad),
                          0.5 * (b.lon_min_rad + b.lon_max_rad));
  });
  std::error_code ec;
  std::filesystem::remove(path, ec);
  return 0;
}
