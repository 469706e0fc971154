// Gravity benchmarks: one full acceleration evaluation (potential + gradient)
// of LP165P 165x165 (file), a synthetic 165x165 field (always available),
// LP165P 50x50 and the builtin 8x8 field. Points cycle over a ring of 64
// positions at 20 km altitude so the branch predictor and caches see a
// realistic mix of latitudes.

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "env/gravity.h"
#include "env/gravity_field.h"
#include "env/gravity_sh.h"

namespace trnsim {
namespace {

const std::filesystem::path kLp165p =
    std::filesystem::path(TRNSIM_SHARED_DATA_DIR) / "moon" / "LP165P.cof";

std::vector<Eigen::Vector3d> Points() {
  std::vector<Eigen::Vector3d> points;
  Rng rng = RngStreams(11, 0).Stream("bench");
  for (int i = 0; i < 64; ++i) {
    Eigen::Vector3d d(rng.Normal(), rng.Normal(), rng.Normal());
    points.push_back((1738000.0 + 20000.0) * d.normalized());
  }
  return points;
}

void RunModel(benchmark::State& state, const GravityModel& model) {
  const std::vector<Eigen::Vector3d> points = Points();
  std::size_t i = 0;
  for (auto _ : state) {
    double U = 0.0;
    Eigen::Vector3d a;
    model.CalcPotentialAndAcceleration(points[i++ & 63], &U, &a);
    benchmark::DoNotOptimize(U);
    benchmark::DoNotOptimize(a);
  }
  const double terms = 0.5 * (model.degree() + 1.0) * (model.degree() + 2.0);
  state.counters["terms"] = terms;
  state.counters["ns_per_term"] =
      benchmark::Counter(terms * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Lp165pFile(benchmark::State& state) {
  if (!std::filesystem::exists(kLp165p)) {
    state.SkipWithError("LP165P.cof absent (../shared/data/moon); see BM_Synthetic165");
    return;
  }
  const auto model = MakeGravityModel(kLp165p.string(), static_cast<int>(state.range(0)));
  RunModel(state, *model);
}
BENCHMARK(BM_Lp165pFile)->Arg(165)->Arg(50)->Unit(benchmark::kMicrosecond);

void BM_Synthetic165(benchmark::State& state) {
  SphericalHarmonicCoefficients k;
  k.name = "synthetic";
  k.source = "bench";
  k.gm_m3ps2 = 4.902801056e12;
  k.reference_radius_m = 1738000.0;
  k.Resize(165);
  Rng rng = RngStreams(12, 0).Stream("coefficients");
  for (int n = 2; n <= 165; ++n) {
    for (int m = 0; m <= n; ++m) {
      k.C[SphericalHarmonicCoefficients::Index(n, m)] = rng.Normal(0.0, 1e-4 / (n * n));
      k.S[SphericalHarmonicCoefficients::Index(n, m)] = m ? rng.Normal(0.0, 1e-4 / (n * n)) : 0;
    }
  }
  const SphericalHarmonicGravity model(k, 165);
  RunModel(state, model);
}
BENCHMARK(BM_Synthetic165)->Unit(benchmark::kMicrosecond);

void BM_Builtin(benchmark::State& state) {
  const auto model = MakeGravityModel("builtin", -1);
  RunModel(state, *model);
}
BENCHMARK(BM_Builtin)->Unit(benchmark::kNanosecond);

void BM_PointMass(benchmark::State& state) {
  const auto model = MakeGravityModel("point-mass", 0);
  RunModel(state, *model);
}
BENCHMARK(BM_PointMass)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace trnsim

BENCHMARK_MAIN();
