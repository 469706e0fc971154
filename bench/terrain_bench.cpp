// Terrain benchmarks: DEM query throughput (bilinear, bicubic; LDEM_4 when
// ../shared/data is present, else a synthetic global raster of the same
// size), procedural-raster and stack queries, and procedural generation of a
// 2 km x 2 km region at 1 m; procedural detail (env/world_detail.h): a
// 257 x 257 tile at levels 0 / 3 / 6 (0.1 / 0.8 / 6.4 m posts) of the nominal
// world's detail on one core, and a cached query.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <vector>

#include "bench/bench_worlds.h"
#include "core/log.h"
#include "core/rng.h"
#include "env/dem.h"
#include "env/procedural.h"
#include "env/terrain_stack.h"
#include "env/world_detail.h"

namespace trnsim {
namespace {

std::unique_ptr<RasterTerrain> GlobalDem(Interpolation interp) {
  const std::filesystem::path lbl =
      std::filesystem::path(TRNSIM_SHARED_DATA_DIR) / "moon/LDEM_4.LBL";
  if (std::filesystem::exists(lbl)) return LoadDem(lbl, interp);
  GeoGrid g;  // synthetic stand-in: LDEM_4's grid
  g.rows = 720;
  g.cols = 1440;
  g.lat0_rad = 89.875 * kDegToRad;
  g.dlat_rad = -0.25 * kDegToRad;
  g.lon0_rad = 0.125 * kDegToRad;
  g.dlon_rad = 0.25 * kDegToRad;
  GeoRaster r(g);
  for (int i = 0; i < g.rows; ++i) {
    for (int j = 0; j < g.cols; ++j)
      r.at(i, j) = static_cast<float>(1000 * std::sin(0.05 * i + 0.03 * j));
  }
  r.Update();
  return std::make_unique<RasterTerrain>(std::move(r), ReferenceSurface::Sphere(1737400.0), interp,
                                         "synthetic");
}

struct Points {
  std::vector<double> lat, lon;
};
// Random points in a box (deterministic).
Points MakePoints(double lat0, double lat1, double lon0, double lon1, int n = 4096) {
  Rng rng(42);
  Points p;
  for (int i = 0; i < n; ++i) {
    p.lat.push_back(rng.Uniform(lat0, lat1));
    p.lon.push_back(rng.Uniform(lon0, lon1));
  }
  return p;
}

void RunQueries(benchmark::State& state, const TerrainSource& t, const Points& p) {
  size_t i = 0;
  const size_t n = p.lat.size();
  for (auto _ : state) {
    benchmark::DoNotOptimize(t.CalcHeight(p.lat[i], p.lon[i]));
    i = (i + 1 == n) ? 0 : i + 1;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_DemQueryBilinear(benchmark::State& state) {
  spdlog::set_level(spdlog::level::warn);
  static const auto dem = GlobalDem(Interpolation::kBilinear);
  RunQueries(state, *dem, MakePoints(-1.5, 1.5, -kPi, kPi));
  state.SetLabel(dem->description());
}
BENCHMARK(BM_DemQueryBilinear);

void BM_DemQueryBicubic(benchmark::State& state) {
  spdlog::set_level(spdlog::level::warn);
  static const auto dem = GlobalDem(Interpolation::kBicubic);
  RunQueries(state, *dem, MakePoints(-1.5, 1.5, -kPi, kPi));
}
BENCHMARK(BM_DemQueryBicubic);

// The same raster without the sphere -> ellipsoid conversion (native grid).
void BM_DemNativeBilinear(benchmark::State& state) {
  spdlog::set_level(spdlog::level::warn);
  static const auto dem = GlobalDem(Interpolation::kBilinear);
  const Points p = MakePoints(-1.5, 1.5, -kPi, kPi);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dem->raster().Sample(p.lat[i], p.lon[i], Interpolation::kBilinear));
    i = (i + 1) & 4095;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DemNativeBilinear);

ProceduralTerrainConfig Site2km() {
  ProceduralTerrainConfig c;  // defaults: 2 km x 2 km at 1 m, craters + rocks + fBm
  c.seed = 1;
  return c;
}

void BM_ProceduralRasterQueryBilinear(benchmark::State& state) {
  spdlog::set_level(spdlog::level::warn);
  static const auto t = MakeProceduralTerrainSource(Site2km());
  const double d = 0.03 * kDegToRad;
  RunQueries(state, *t, MakePoints(-d, d, -d, d));
}
BENCHMARK(BM_ProceduralRasterQueryBilinear);

void BM_StackQueryAtSite(benchmark::State& state) {
  spdlog::set_level(spdlog::level::warn);
  static const auto stack = [] {
    auto s = std::make_unique<TerrainStack>(GlobalDem(Interpolation::kBicubic));
    ProceduralTerrainConfig outer = Site2km();
    outer.size_east_m = outer.size_north_m = 8000;
    outer.resolution_m = 4;
    outer.craters.d_min_m = 16;
    s->AddLayer(MakeProceduralTerrainSource(outer), {BlendMode::kAdd, 0.0});
    ProceduralTerrainConfig inner = Site2km();
    inner.craters.d_max_m = 16;
    s->AddLayer(MakeProceduralTerrainSource(inner), {BlendMode::kAdd, 0.0});
    return s;
  }();
  const double d = 0.03 * kDegToRad;
  RunQueries(state, *stack, MakePoints(-d, d, -d, d));
}
BENCHMARK(BM_StackQueryAtSite);

void BM_Generate2kmAt1m(benchmark::State& state) {
  spdlog::set_level(spdlog::level::warn);
  const ProceduralTerrainConfig c = Site2km();
  for (auto _ : state) {
    ProceduralTerrain t = GenerateProceduralTerrain(c);
    benchmark::DoNotOptimize(t.raster.data().data());
    state.counters["craters"] = static_cast<double>(t.craters.size());
    state.counters["rocks"] = static_cast<double>(t.rocks.size());
  }
}
BENCHMARK(BM_Generate2kmAt1m)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_Generate2kmAt1mCratersOnly(benchmark::State& state) {
  spdlog::set_level(spdlog::level::warn);
  ProceduralTerrainConfig c = Site2km();
  c.rocks.enabled = false;
  c.roughness.enabled = false;
  for (auto _ : state) {
    ProceduralTerrain t = GenerateProceduralTerrain(c);
    benchmark::DoNotOptimize(t.raster.data().data());
  }
}
BENCHMARK(BM_Generate2kmAt1mCratersOnly)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace trnsim

namespace trnsim {
namespace {

// Posts per second of tile generation (a fresh tile each iteration: no cache).
void BM_DetailTile(benchmark::State& state) {
  const WorldDetail w(NominalDetail());
  const int level = static_cast<int>(state.range(0));
  const double s = w.LevelSpacing(level);
  constexpr int n = WorldDetail::kTile + 1;
  int64_t k = 0;
  for (auto _ : state) {
    const double x0 = static_cast<double>(k++) * WorldDetail::kTile * s;
    benchmark::DoNotOptimize(w.Generate(x0, 0.0, s, n, n));
  }
  state.counters["posts_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * n * n, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DetailTile)->Arg(0)->Arg(3)->Arg(6)->Unit(benchmark::kMillisecond);

// A query at 0.5 m spacing from warm tiles (bilinear in the level-2 tile).
void BM_DetailCachedQuery(benchmark::State& state) {
  const WorldDetailTerrain t(NominalDetail());
  Rng rng(5);
  const double lat0 = 0.0, lon0 = 23.5 * kDegToRad, span = 200.0 / 1738000.0;
  for (int i = 0; i < 1000; ++i) {
    benchmark::DoNotOptimize(
        t.CalcHeightAt(lat0 + rng.Uniform(-span, span), lon0 + rng.Uniform(-span, span), 0.5));
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        t.CalcHeightAt(lat0 + rng.Uniform(-span, span), lon0 + rng.Uniform(-span, span), 0.5));
  }
}
BENCHMARK(BM_DetailCachedQuery);

}  // namespace
}  // namespace trnsim

BENCHMARK_MAIN();
