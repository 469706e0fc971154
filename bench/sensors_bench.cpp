// Cost of the altimeter and velocimeter samples over the terrain ray-march
// (render/ray_march.h): over an analytic terrain (a sum of sines, 100 m
// amplitude, resolution 5 m: the marcher's own cost plus the geodetic
// conversions) and over a procedural raster terrain (DEM look-ups included).

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>

#include "core/frames.h"
#include "env/moon.h"
#include "env/procedural.h"
#include "render/ray_march.h"
#include "sensors/altimeter.h"
#include "sensors/velocimeter.h"

namespace trnsim {
namespace {

class SineTerrain : public TerrainSource {
 public:
  double CalcHeight(double lat, double lon) const override {
    ++evaluations;
    const double a = Ellipsoid::Moon().a();
    const double e = a * lon * std::cos(lat), n = a * lat;
    return 60.0 * std::sin(e / 900.0) * std::cos(n / 1300.0) + 40.0 * std::sin((e + n) / 350.0);
  }
  bool Covers(double, double) const override { return true; }
  GeoBox bounds() const override { return {}; }
  double resolution_m() const override { return 5.0; }
  std::string description() const override { return "sines"; }
  mutable int64_t evaluations = 0;  // height look-ups (bench statistic only)
};

KinematicState StateAt(double alt_m, double tilt_rad) {
  const Ellipsoid& e = Ellipsoid::Moon();
  KinematicState s;
  const double lat = 0.01, lon = 0.02;
  s.p_MB_M = e.CalcCartesian({lat, lon, alt_m});
  const Eigen::Matrix3d R_ML = e.CalcRotationEnu(lat, lon);
  s.v_MB_M = R_ML * Eigen::Vector3d(150.0, 0.0, -20.0);
  s.R_MB = R_ML * RotY(tilt_rad);  // body axes = ENU, tilted about North
  return s;
}

void BM_AltimeterNadir(benchmark::State& state) {
  const SineTerrain terrain;
  const TerrainRayMarcher marcher(terrain);
  Altimeter alt(AltimeterConfig{}, RngStreams(1, 0).Stream("altimeter"));
  const KinematicState s = StateAt(static_cast<double>(state.range(0)), 0.0);
  for (auto _ : state) benchmark::DoNotOptimize(alt.CalcSample(s, marcher, terrain));
  state.counters["height_evals"] = benchmark::Counter(static_cast<double>(terrain.evaluations),
                                                      benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_AltimeterNadir)->Arg(100)->Arg(2000)->Arg(19000)->Arg(100000);

void BM_AltimeterSlant30(benchmark::State& state) {
  const SineTerrain terrain;
  const TerrainRayMarcher marcher(terrain);
  AltimeterConfig c;
  c.pointing = AltimeterPointing::kBody;
  Altimeter alt(c, RngStreams(1, 0).Stream("altimeter"));
  const KinematicState s = StateAt(static_cast<double>(state.range(0)), 30.0 * kDegToRad);
  for (auto _ : state) benchmark::DoNotOptimize(alt.CalcSample(s, marcher, terrain));
  state.counters["height_evals"] = benchmark::Counter(static_cast<double>(terrain.evaluations),
                                                      benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_AltimeterSlant30)->Arg(100)->Arg(2000)->Arg(19000);

// The same over procedural terrain (craters, rocks, fBm; bilinear raster,
// 4 km x 4 km at 2 m) generated once: the DEM look-up cost included.
const TerrainSource& ProceduralTerrainForBench() {
  static const std::unique_ptr<RasterTerrain> terrain = [] {
    ProceduralTerrainConfig c;
    c.site_lat_rad = 0.01;
    c.site_lon_rad = 0.02;
    c.size_east_m = c.size_north_m = 4000.0;
    c.resolution_m = 2.0;
    c.seed = 7;
    return MakeProceduralTerrainSource(c);
  }();
  return *terrain;
}

void BM_AltimeterProcedural(benchmark::State& state) {
  const TerrainSource& terrain = ProceduralTerrainForBench();
  const TerrainRayMarcher marcher(terrain);
  AltimeterConfig c;
  c.pointing = AltimeterPointing::kBody;
  Altimeter alt(c, RngStreams(1, 0).Stream("altimeter"));
  const double tilt = static_cast<double>(state.range(1)) * kDegToRad;
  const KinematicState s = StateAt(static_cast<double>(state.range(0)), tilt);
  AltimeterSample m;
  for (auto _ : state) {
    m = alt.CalcSample(s, marcher, terrain);
    benchmark::DoNotOptimize(m);
  }
  if (!m.valid) state.SkipWithError("no valid sample (ray left the terrain?)");
}
BENCHMARK(BM_AltimeterProcedural)
    ->Args({100, 0})
    ->Args({2000, 0})
    ->Args({19000, 0})
    ->Args({100, 30})
    ->Args({2000, 30});

void BM_Velocimeter(benchmark::State& state) {
  const SineTerrain terrain;
  Velocimeter vel(VelocimeterConfig{}, RngStreams(1, 0).Stream("velocimeter"));
  const KinematicState s = StateAt(1500.0, 0.0);
  for (auto _ : state) benchmark::DoNotOptimize(vel.CalcSample(s, terrain));
}
BENCHMARK(BM_Velocimeter);

}  // namespace
}  // namespace trnsim

BENCHMARK_MAIN();
