// map.json text -> ReadMapDatabase. The MAPDIR's ortho.tif and dem.tif are
// a fixed 16 x 16 map at 12 m about (0, 0) deg, written once (the grid of the
// seed map.json, which `trnsim trn map` wrote: fuzz/make_corpus.sh); a map
// that loads is then queried for its image, a 3-D point and a pixel.
#include <filesystem>

#include "env/geo_raster.h"
#include "fuzz/fuzz_util.h"
#include "fuzz/fuzz_util_files.h"
#include "trn/map_database.h"

namespace {
std::filesystem::path g_dir;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  using namespace trnsim;
  fuzz::QuietLogs();
  g_dir = fuzz::TempPath("mapdir");
  trn::MapConfig c;
  c.size_east_m = c.size_north_m = 192.0;
  c.gsd_m = 12.0;
  const GeoGrid grid = MakeLocalGrid(0.0, 0.0, c.size_east_m, c.size_north_m, c.gsd_m);
  GeoRaster ortho(grid), dem(grid);
  for (float& v : ortho.mutable_data()) v = 0.1f;
  ortho.Update();
  dem.Update();
  trn::WriteMapDatabase(trn::MapDatabase(c, std::move(ortho), std::move(dem), "fuzz"), g_dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace trnsim;
  fuzz::WriteBytes(g_dir / "map.json", data, size);
  fuzz::ExpectOnlyTypedErrors([&] {
    const trn::MapDatabase map = trn::ReadMapDatabase(g_dir);
    const trn::GrayImage img = map.CalcMapImage();
    TRNSIM_DEMAND(img.width == map.grid().cols && img.height == map.grid().rows);
    (void)map.CalcPointM(0.5 * img.width, 0.5 * img.height);
    (void)map.CalcPixel(map.config().center_lat_rad, map.config().center_lon_rad);
  });
  return 0;
}
