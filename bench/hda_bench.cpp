// HDA processing of a 100 m x 100 m region at 0.1 m from 9 frames (a 3 x 3
// gimbal mosaic of 34 m tiles, 1 m overlap, 0.075 m sampling: 1.85 million
// returns) for the LSAM's 12 m footprint: the whole chain (to L, voxel grid,
// statistical outlier removal, gridding, per-cell plane fits, distance
// transform, site selection) and its parts. Single thread.

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "hda/hda.h"

namespace trnsim {
namespace {

double Terrain(double e, double n) {
  double z = 0.8 * std::sin(0.07 * e) * std::cos(0.05 * n) + 0.02 * e;
  // A lattice of 0.4 m rocks every 19 m.
  const double re = std::remainder(e, 19.0), rn = std::remainder(n, 19.0);
  const double d2 = re * re + rn * rn;
  if (d2 < 0.16) z += std::sqrt(0.16 - d2);
  return z;
}

struct Scene {
  LandingFrame L{0.0, 23.5 * kDegToRad};
  std::vector<HdaFrame> frames;
  std::vector<Eigen::Vector3f> points_L;
  HdaConfig config;
  Scene() {
    config.max_region_size_m = 100.0;
    std::mt19937_64 rng(1);
    std::normal_distribution<double> noise(0.0, 0.02);
    const double tile = 34.0, step = 0.075;
    for (int a = -1; a <= 1; ++a) {
      for (int b = -1; b <= 1; ++b) {
        HdaFrame f;
        const int n = static_cast<int>(tile / step);
        for (int i = 0; i < n; ++i) {
          for (int j = 0; j < n; ++j) {
            const double e = a * 33.0 - 0.5 * tile + j * step;
            const double nn = b * 33.0 - 0.5 * tile + i * step;
            const Eigen::Vector3d p_L(e, nn, Terrain(e, nn) + noise(rng));
            f.points_M.push_back(L.ToM(p_L));
            points_L.emplace_back(p_L.cast<float>());
          }
        }
        frames.push_back(std::move(f));
      }
    }
  }
};

const Scene& GetScene() {
  static const Scene s;
  return s;
}

void BM_HdaNineFrames100m(benchmark::State& state) {
  const Scene& s = GetScene();
  for (auto _ : state) {
    HdaResult r = CalcHazardMap(s.frames, s.L, s.config);
    benchmark::DoNotOptimize(r.hazard_fraction);
  }
  state.counters["points"] = static_cast<double>(s.points_L.size());
}
BENCHMARK(BM_HdaNineFrames100m)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// The filters alone: voxel grid only (arg 0), voxel grid + outlier removal
// on the bucket grid (arg 1, the default) or with PCL's k-d tree filter (arg 2).
void BM_HdaPointFilters(benchmark::State& state) {
  const Scene& s = GetScene();
  HdaConfig c = s.config;
  if (state.range(0) == 0) c.outlier_neighbours = 0;
  if (state.range(0) == 2) c.outlier_method = OutlierMethod::kPcl;
  size_t kept = 0;
  for (auto _ : state) {
    kept = FilterPoints(s.points_L, c).size();
    benchmark::DoNotOptimize(kept);
  }
  state.counters["kept"] = static_cast<double>(kept);
}
BENCHMARK(BM_HdaPointFilters)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

void BM_HdaMapFromGrid(benchmark::State& state) {
  const Scene& s = GetScene();
  HdaConfig c = s.config;
  c.voxel_leaf_m = 0.0;
  c.outlier_neighbours = 0;
  const HdaResult pre = CalcHazardMapFromPoints(s.points_L, c, {0, 0});
  for (auto _ : state) {
    HdaResult r = CalcHazardMapFromGrid(pre.elevation, s.config, {0, 0});
    benchmark::DoNotOptimize(r.hazard_fraction);
  }
  state.counters["cells"] = static_cast<double>(pre.elevation.z_m.size());
}
BENCHMARK(BM_HdaMapFromGrid)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

}  // namespace
}  // namespace trnsim

BENCHMARK_MAIN();
